"""Records written before steering became a config group (a scanning MBON as the readout
``mbnav.models.ScanningMBON`` with ``readout.every`` ...) read as today's MBON + steering=scan,
so such a folder resumes instead of being refused."""

from __future__ import annotations

from mbnav.results import same_params, trial_defining, upgraded, with_defaults

OLD = {"readout._target_": "mbnav.models.ScanningMBON", "readout.n_kc": 1000,
       "readout.learning_rate": 1.0, "readout.every": 5, "readout.arc_deg": 60.0,
       "readout.samples": 7, "steering.alpha": 3.97, "encoder.n_kc": 1000}
NOW = {"readout._target_": "mbnav.models.MBON", "readout.n_kc": 1000,
       "readout.learning_rate": 1.0, "readout.weight_bits": None,
       "steering._target_": "mbnav.nav.ScanSteering", "steering.every": 5,
       "steering.arc_deg": 60.0, "steering.samples": 7, "encoder.n_kc": 1000}


def test_an_old_scanning_record_matches_todays_params():
    had = with_defaults(upgraded(OLD), NOW, {"readout.weight_bits": None}.get)
    assert same_params(trial_defining(had), trial_defining(NOW)) is None
    assert same_params(trial_defining(with_defaults(OLD, NOW, lambda k: None)),
                       trial_defining(NOW)) is not None          # without the upgrade: refused


def test_other_records_are_left_as_they_are():
    lateral = {"readout._target_": "mbnav.models.MBON", "steering.alpha": 3.97}
    assert upgraded(lateral) == lateral and upgraded(lateral) is not lateral
    assert upgraded({}) == {}
