"""budget.py - what a validation run renders: the estimator x pattern matrix of each budget,
how many samples each configuration gets, the convergence series and the lecture's experiment.

A budget is defined by the bias it must resolve, not by a sample count: every configuration
gets enough shadow rays that 5 standard errors of its global relative mean are at most
`target_bias` (0.5 %), from a short pilot render of the same estimator (its own variance
estimate per sample), times a safety factor. The run then reports the standard error it
actually reached, from penumbra compare.
"""
import math
from dataclasses import dataclass, field

ESTIMATORS = ("area", "solid-angle", "hemisphere", "cosine", "mis")
PATTERNS = ("independent", "grid", "stratified", "halton", "sobol")


@dataclass(frozen=True)
class Config:
    estimator: str
    pattern: str
    fixed: bool = False

    @property
    def id(self):
        return "%s-%s%s" % (self.estimator, self.pattern, "-fixed" if self.fixed else "")

    @property
    def label(self):
        return "%s / %s%s" % (self.estimator, self.pattern, " (fixed)" if self.fixed else "")

    @property
    def batched(self):
        """K copies of the pattern: the render's own variance is not that of a stratified or
        QMC estimate (it over-states it 10-100x), so K randomised replicates give it."""
        return self.fixed or self.pattern != "independent"

    @property
    def replicated(self):
        """A randomised (per-pixel) stratified, grid, Halton or Sobol pattern: one render with
        --replicates K, whose variance layer is the variance of the replicates' mean,
        calibrated for the pattern; its pixels stay independent, so every gate applies."""
        return self.batched and not self.fixed

    @property
    def correlated(self):
        """One pattern shared by every pixel: the pixels of a render are correlated, so only
        the spread over K seeds of each sum is a variance (compare --test-batch), and
        block_chi2 and the variance check do not apply (compare --correlated-pixels)."""
        return self.fixed


@dataclass
class Budget:
    name: str
    matrix: list
    convergence: list
    target_bias: float = 0.005   # relative global bias to resolve ...
    sigmas: float = 5.0          # ... at this many standard errors
    batch: int = 8               # K seeds for batch means (compare needs K >= 8)
    safety: float = 1.25         # pilot variance estimates are noisy, colours differ
    pilot_rays: int = 16
    min_rays: int = 16           # per render: below this the images say nothing
    max_samples: float = 4e8     # per configuration (all its renders): about 25 CPU-s here; a
                                 # configuration that would need more is capped and reported
    conv_counts: tuple = (1, 4, 16, 64, 256)
    experiment_res: tuple = (256, 256)
    family_alpha: float = 0.01   # false-alarm rate of a whole run (every configuration x gate)
    seed_offset: int = 0         # added to every seed of the run (--seed-offset): disjoint streams
    family_size: int = 0         # --family-size N: split the family alpha over N tests, if larger
    gate_alpha: float = 0.01     # per gate, set by set_family() from the number of configurations
    notes: list = field(default_factory=list)

    @property
    def target_stderr(self):
        return self.target_bias / self.sigmas


def _cfgs(spec):
    out = []
    for est, pats in spec:
        for p in pats:
            fixed = p.endswith("!")
            out.append(Config(est, p.rstrip("!"), fixed))
    return out


# "!" marks a fixed pattern (one pattern for every pixel).
_QUICK = [
    ("area", ("independent", "stratified", "grid", "halton", "sobol", "stratified!")),
    ("solid-angle", ("independent", "stratified", "sobol")),
    ("mis", ("independent", "sobol")),
    ("cosine", ("independent", "stratified")),
    ("hemisphere", ("independent",)),
]
_FULL = [
    ("area", ("independent", "stratified", "grid", "halton", "sobol", "stratified!")),
    ("solid-angle", ("independent", "stratified", "grid", "halton", "sobol")),
    ("mis", ("independent", "stratified", "sobol")),
    ("cosine", ("independent", "stratified")),
    ("hemisphere", ("independent",)),
]
# Directional sampling of small lights needs ~1000x the samples of area sampling for the same
# error (the experiment shows why), so its pattern variants are kept few: they cost most of
# the full budget's time and test the same pattern code as the area-sampling variants.
_CONV_QUICK = [("area", "independent"), ("area", "stratified"), ("area", "sobol"),
               ("cosine", "independent"), ("cosine", "stratified")]
_CONV_FULL = _CONV_QUICK + [("solid-angle", "independent"), ("solid-angle", "sobol"),
                            ("hemisphere", "independent"), ("mis", "independent")]


def get(name):
    if name == "quick":
        return Budget("quick", _cfgs(_QUICK), _CONV_QUICK)
    if name == "full":
        return Budget("full", _cfgs(_FULL), _CONV_FULL)
    raise ValueError(name)


MAX_STAGES = 3         # renders of one configuration on fresh seeds until the target is resolved
GATES_INDEPENDENT = 5  # global, block_max, block_chi2, variance (two tails)
GATES_CORRELATED = 2   # global, block_max


def set_family(budget, configs):
    """Splits the run's false-alarm rate over the calibrated gates of its comparisons by Sidak:
    alpha = 1 - (1 - family)^(1 / n_tests), n_tests = 5 per configuration with independent
    pixels (global, block_max, block_chi2 and the variance check's two tails) and 2 with
    correlated ones (global, block_max). Without it, 14 configurations at compare's defaults
    (alpha 0.01 per gate) would raise a false alarm in about a quarter of runs; the
    pixel_gross gate (a fraction of Sidak-limit exceedances) adds a negligible rate and keeps
    its default. `configs` is the list of Config objects gated (one per scene and config), or
    a number of comparisons with independent pixels."""
    if isinstance(configs, int):
        n = GATES_INDEPENDENT * configs
    else:
        n = sum(GATES_CORRELATED if c.correlated else GATES_INDEPENDENT for c in configs)
    n = max(n, budget.family_size)  # a subset run that must gate like the whole run
    budget.gate_alpha = 1.0 - (1.0 - budget.family_alpha) ** (1.0 / max(1, n))
    return budget


def gate_options(budget, cfg=None):
    a = "%.6g" % budget.gate_alpha
    opts = ["--alpha-global", a, "--alpha-block", a, "--p-chi2", a, "--alpha-var", a]
    if cfg is not None and cfg.correlated:
        opts.append("--correlated-pixels")
    if cfg is not None and cfg.replicated:
        # the variance layer of K replicates: each pixel's variance has K - 1 dof (compare's
        # scores are then Student t, mapped to z; docs/compare.md)
        opts += ["--variance-dof", str(budget.batch - 1)]
    return opts


def family_tests(n_scenes, budget):
    """The number of calibrated tests of this budget's matrix over n_scenes scenes (what
    set_family splits the family alpha over for a whole run)."""
    return n_scenes * sum(GATES_CORRELATED if c.correlated else GATES_INDEPENDENT for c in budget.matrix)


def seed(budget, s):
    """Seed s of the run (pilots 9001, batches 1..2K), shifted by --seed-offset."""
    return int(s) + budget.seed_offset


def restrict(budget, estimators=None, patterns=None):
    """Keeps the configurations whose estimator and pattern are listed (None: all)."""
    def keep(e, p):
        return (not estimators or e in estimators) and (not patterns or p in patterns)
    budget.matrix = [c for c in budget.matrix if keep(c.estimator, c.pattern)]
    budget.convergence = [(e, p) for e, p in budget.convergence if keep(e, p)]
    return budget


def round_for_pattern(pattern, m):
    """The smallest count >= m that suits the pattern: a perfect square for grid and
    stratified (a full nx x nx grid), a power of two for Sobol and Halton (complete nets)."""
    m = max(1, int(math.ceil(m)))
    if pattern in ("grid", "stratified"):
        k = int(math.isqrt(m))
        return k * k if k * k == m else (k + 1) ** 2
    if pattern in ("sobol", "halton"):
        return 1 << (m - 1).bit_length()
    return m


def plan(budget, cfg, rel_var_per_sample, npix):
    """(shadow rays per render, renders, capped) so that the global relative standard error
    of the (batch-mean) image is at most the target: se^2 = s2 / (npix * total samples),
    s2 = the pilot's relative variance per sample. A stratified or QMC pattern has at most
    that variance, so the count is conservative; a fixed pattern correlates pixels and does
    not reach it (reported as such)."""
    need = budget.safety * rel_var_per_sample / (npix * budget.target_stderr ** 2)
    k = budget.batch if cfg.batched else 1
    per = max(need / k, budget.min_rays)
    cap = max(budget.min_rays, budget.max_samples / (npix * k))
    capped = per > cap
    # (rounding up to the pattern's size may exceed the cap by up to 2x for Sobol and Halton)
    return round_for_pattern(cfg.pattern, min(per, cap)), k, capped


# The lecture's experiment (soft-shadow scene, exact reference): groups of renders shown side
# by side. Each item: (label, estimator, pattern, fixed, spp, shadow rays).
EXPERIMENT = [
    ("fixed_vs_random", "4 eye rays x 1 shadow ray: one pattern for all pixels vs a random one per pixel", [
        ("4x1 fixed", "area", "stratified", True, 4, 1),
        ("4x1 random", "area", "stratified", False, 4, 1),
    ]),
    ("grid_vs_stratified", "4 x 16 / 4 x 64 / 4 x 100: uniform grid vs stratified", [
        ("4x16 uniform grid", "area", "grid", True, 4, 16),
        ("4x16 stratified", "area", "stratified", False, 4, 16),
        ("4x64 uniform grid", "area", "grid", True, 4, 64),
        ("4x64 stratified", "area", "stratified", False, 4, 64),
        ("4x100 uniform grid", "area", "grid", True, 4, 100),
        ("4x100 stratified", "area", "stratified", False, 4, 100),
    ]),
    ("eye_vs_shadow", "4 x 16 vs 64 x 1: the same 64 samples as shadow rays or as eye rays", [
        ("4x16 stratified", "area", "stratified", False, 4, 16),
        ("64x1 stratified", "area", "stratified", False, 64, 1),
    ]),
    ("area_vs_cosine", "area sampling vs projected-solid-angle (cosine) sampling at 4 x 100", [
        ("4x100 area", "area", "stratified", False, 4, 100),
        ("4x100 cosine", "cosine", "stratified", False, 4, 100),
    ]),
]
