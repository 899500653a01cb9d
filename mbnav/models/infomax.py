"""InfoMax: a familiarity network trained online by the infomax rule (Baddeley et al. 2012).

Baddeley, Graham, Husbands & Philippides (2012), "A model of ant route navigation driven by
scene familiarity", PLoS Comput Biol 8(1): e1002336. One layer of N_H hidden units reads the N
inputs of a view through weights W (N_H × N); training pushes W toward an independent-components
code of the training views (Bell & Sejnowski's infomax, in its natural-gradient form), which makes
the hidden activations small on views like those learned:

    x ← (x − mean(x)) / std(x)                       each view, over its N inputs
    W_ij ~ N(0, 1), then each row i to mean 0, SD 1   at reset (seeded torch.Generator)
    h = W x,   y = tanh(h)                            (N_H,)
    W ← W + (η / N) · (W − (y + h) hᵀ W)              each training view, ``passes`` times
    d(x) = Σ_i |h_i|                                  novelty (low = familiar)

Views are learned one at a time, in the order given (the rule does not commute). The inputs may
be any real codes: pixels (``encoder=perfect``, the paper's model, N = 726) or another encoder's
codes taken as 0/1 floats (``encoder=flyhash``: N = N_KC). A code with zero spread (all inputs
equal) is only centred.

The learning rate η: one update scales h along the view by about 1 − η·|h|²/N, and at W's
random start |h|²/N is roughly χ² with N_H degrees of freedom (mean N_H), so η·N_H must stay
below about 2 for large N_H, and well below it for few hidden units, whose |h|² spreads widely
(on the paper route's 25 views, η·N_H = 1 diverges for 17 of 100 starts at N_H = 1 and none at
N_H ≥ 16; η·N_H = 0.25 for none of them from N_H = 1 to 64). When W diverges, ``learn`` keeps
nothing and raises; the error names a rate that keeps W finite on the same views from the same
start (found by halving the rate and bisecting: ``stable_rate``), or says that none down to
η·2⁻³⁰ does. The default η = 2e-3 (η·N_H ≈ 1.45 at N_H = N = 726) gives the paper route's
views a rotational minimum at 0° and keeps W finite over 1,000 views; smaller rates learn less
per view (docs/infomax.md: the rates tried and their trials).

``size_bits()`` is N_H·N weights at 32 bits (float32), whatever the number of views learned;
``entropy_bound_bits`` is the same count: real weights have no smaller Shannon bound.

Example (4 inputs, 4 hidden units):
    >>> import torch
    >>> net = InfoMax(4, seed=0, learning_rate=0.1)
    >>> views = torch.tensor([[0.0, 1, 2, 3], [0.0, 3, 1, 2]])
    >>> net.learn(views[:1])                      # the first view only
    >>> [round(d, 1) for d in net.novelty(views).tolist()]   # learned, unseen
    [1.8, 9.5]
    >>> net.size_bits(), net.n_learned            # 4 x 4 float32 weights
    (512, 1)
"""

from __future__ import annotations

import math

import torch
from torch import nn

from mbnav.config import SEED_MAX, check_int, check_real, fail
from mbnav.models._validate import as_codes
from mbnav.models.protocols import require_learned


def standardise(x: torch.Tensor) -> torch.Tensor:
    """Each row of x (B, N) to zero mean and unit variance (population SD); a constant row is
    only centred. float64 in, float64 out."""
    x = x - x.mean(dim=1, keepdim=True)
    sd = x.pow(2).mean(dim=1, keepdim=True).sqrt()
    return x / torch.where(sd > 0, sd, torch.ones_like(sd))


def initial_weights(n_hidden: int, n_in: int, seed: int) -> torch.Tensor:
    """W (n_hidden, n_in) float64: Gaussian from ``torch.Generator().manual_seed(seed)``, each
    row then set to mean 0 and SD 1 (population SD; a single input gets a row of 0)."""
    gen = torch.Generator().manual_seed(int(seed))
    w = torch.randn(n_hidden, n_in, generator=gen, dtype=torch.float64)
    return standardise(w)


class InfoMax(nn.Module):
    """The InfoMax readout: see the module docstring.

    ``n_kc``: the width N of the codes it reads (the encoder's ``n_out``; a run fills it in, as
    for the MBON); ``seed``: W's start (a run passes the trial's seed); ``n_hidden``: N_H, None
    for N; ``learning_rate``: η in (0, 1]; ``passes``: updates per training view.

    ``weights`` (N_H, N) float32 and ``learned`` (the number of views learned) are buffers, so
    ``state_dict()`` holds what was learned. The update runs in float64 and is stored back as
    float32 after each ``learn`` call; novelty is computed in float32.
    """

    #: how far the divergence error searches for a rate that works: learning_rate · 2^-k, k ≤ this
    hint_halvings = 30

    def __init__(self, n_kc: int, seed: int = 0, n_hidden: int | None = None,
                 learning_rate: float = 2e-3, passes: int = 1):
        super().__init__()
        self.n_kc = check_int("n_kc", n_kc, 1)
        self.seed = check_int("seed", seed, 0, SEED_MAX)
        self.n_hidden = self.n_kc if n_hidden is None else check_int("n_hidden", n_hidden, 1,
                                                                     100_000)
        self.learning_rate = check_real("learning_rate", learning_rate, 0.0, 1.0,
                                        high_open=False)
        self.passes = check_int("passes", passes, 1, 1000)
        self.register_buffer("weights", torch.zeros(self.n_hidden, self.n_kc))   # (N_H, N)
        self.register_buffer("learned", torch.zeros((), dtype=torch.int64))
        self.reset()

    @property
    def n_learned(self) -> int:
        return int(self.learned)

    def reset(self) -> None:
        """W back to its seeded random start; nothing learned."""
        self.weights.copy_(initial_weights(self.n_hidden, self.n_kc, self.seed).float())
        self.learned.fill_(0)

    def _inputs(self, codes) -> tuple[torch.Tensor, bool]:
        arr, was_1d = as_codes(codes, self.n_kc)
        return standardise(torch.from_numpy(arr).to(torch.float64)), was_1d   # (B, N)

    def learn(self, codes) -> None:
        """Apply the rule for each view of codes (B, N) or (N,), in order, ``passes`` times each
        (all passes over one view before the next). If W diverges, nothing is kept and the error
        names a rate that keeps W finite on the same views from the same W (``stable_rate``)."""
        x, _ = self._inputs(codes)                     # (B, N)
        w0 = self.weights.to(torch.float64)            # (N_H, N)
        w = self._apply(w0, x, self.learning_rate)
        if w is None:
            raise fail("learning_rate", self.learning_rate, "small enough that W stays finite "
                       f"(it diverged at n_hidden={self.n_hidden}, n_kc={self.n_kc}; "
                       f"{self._hint(w0, x)})", as_typed=True)
        self.weights.copy_(w)
        self.learned += x.shape[0]

    def _apply(self, w: torch.Tensor, x: torch.Tensor, rate: float) -> torch.Tensor | None:
        """The rule over the views x (B, N) from w (N_H, N) float64 at learning rate ``rate``:
        the new W as float32, or None as soon as W is no longer finite (in float32)."""
        step = rate / self.n_kc
        for view in x:                                 # (N,)
            for _ in range(self.passes):
                h = w @ view                           # (N_H,)
                y = torch.tanh(h)                      # (N_H,)
                w = w + step * (w - torch.outer(y + h, h @ w))   # (y + h) hᵀ W: (N_H, N)
            if not torch.isfinite(h).all():
                return None
        w = w.float()                                  # stored as float32
        return w if torch.isfinite(w).all() else None

    def stable_rate(self, codes, halvings: int = 30) -> float | None:
        """The largest rate of learning_rate · 2^-k (k = 0 .. ``halvings``), refined by 4
        bisection steps toward the next larger one, at which learning ``codes`` (B, N) from the
        current W keeps W finite; None if none does. W is not changed."""
        x, _ = self._inputs(codes)
        return self._stable_rate(self.weights.to(torch.float64), x, halvings)

    def _stable_rate(self, w0: torch.Tensor, x: torch.Tensor, halvings: int) -> float | None:
        good = None
        for k in range(halvings + 1):
            rate = self.learning_rate * 2.0 ** -k
            if self._apply(w0, x, rate) is not None:
                good = rate
                break
        if good is None or good == self.learning_rate:
            return good
        bad = 2 * good                                 # diverged
        for _ in range(4):
            mid = (good + bad) / 2
            if self._apply(w0, x, mid) is not None:
                good = mid
            else:
                bad = mid
        return good

    def _hint(self, w0: torch.Tensor, x: torch.Tensor) -> str:
        """The divergence error's advice: a rate that keeps W finite here, or that none does."""
        halvings = self.hint_halvings
        rate = self._stable_rate(w0, x, halvings)
        n = x.shape[0]
        if rate is None:
            return (f"no rate down to {self.learning_rate * 2.0 ** -halvings:.2g} keeps W "
                    f"finite on these {n} views from this start")
        return (f"learning_rate <= {_two_digits_down(rate):g} keeps W finite on these {n} "
                "views from this start")

    def novelty(self, codes) -> torch.Tensor:
        """d = Σ_i |h_i|, h = W x, for each code: (B,) float32 (0-d for a 1-D code)."""
        require_learned(self.n_learned)
        x, was_1d = self._inputs(codes)               # (B, N)
        d = (x.float() @ self.weights.T).abs().sum(dim=1)   # h = W x: (B, N_H) -> (B,)
        return d[0] if was_1d else d

    def size_bits(self) -> int:
        """N_H·N float32 weights: 32·N_H·N bits, however many views were learned."""
        return 32 * self.n_hidden * self.n_kc

    def check_encoder(self, encoder) -> None:
        """InfoMax reads real (or 0/1) codes of width ``n_kc``; any encoder of that width."""
        if self.n_kc != encoder.n_out:
            raise fail("readout.n_kc", self.n_kc, f"equal to encoder.n_out={encoder.n_out}")

    def entropy_bound_bits(self, encoder) -> float:
        """The weights are real numbers stored as float32: no smaller bound than size_bits()."""
        return float(self.size_bits())

    def extra_repr(self) -> str:
        return (f"n_kc={self.n_kc}, n_hidden={self.n_hidden}, learning_rate="
                f"{self.learning_rate:g}, passes={self.passes}, seed={self.seed}, "
                f"n_learned={self.n_learned}")



def _two_digits_down(rate: float) -> float:
    """``rate`` cut (not rounded) to 2 significant digits: never larger than ``rate``."""
    unit = 10.0 ** (math.floor(math.log10(rate)) - 1)
    cut = float(f"{math.floor(rate / unit + 1e-9) * unit:.2g}")
    return cut if cut <= rate else float(f"{(math.floor(rate / unit) - 1) * unit:.2g}")
