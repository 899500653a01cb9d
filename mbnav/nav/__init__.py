"""Navigation: vision pipeline, steering policies, routes, training, trial loop, metrics,
diagnostics."""

from mbnav.nav.metrics import path_metrics
from mbnav.nav.route import ROUTES, V_TEST, V_TRAIN, Route, get_route
from mbnav.nav.scanning import ScanSteering
from mbnav.nav.steering import LateralSteering, Steering, familiarity_signal, steer
from mbnav.nav.training import Training, train
from mbnav.nav.trial import Noise, TrialResult, run_trial
from mbnav.nav.vision import Vision

__all__ = ["ROUTES", "V_TEST", "V_TRAIN", "LateralSteering", "Noise", "Route", "ScanSteering",
           "Steering", "Training", "TrialResult", "Vision", "familiarity_signal", "get_route",
           "path_metrics", "run_trial", "steer", "train"]
