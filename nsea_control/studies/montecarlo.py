"""Monte Carlo of the step study over the plant's parameter spread (``nsea montecarlo``).

Each sample draws multiplicative factors on the plant's ``I_m``, ``R_m``, ``g_m``, spring
torque, Coulomb/Stribeck friction and magnet remanence from ``[uncertainty]``
(:class:`~nsea_control.params.UncertaintyParams`); the controllers stay the nominal design,
as flashed. Every sample runs the config's step levels under every compared controller. The
samples are drawn at once from one seed, then cut into chunks of ``chunk_samples``; each chunk
is one compiled batch (:func:`nsea_control.sim.simulate`) run where the scheduler says
(:mod:`.executor`) and stored on disk as it finishes, so that an interrupted run resumes
without redoing finished chunks. A scenario's result does not depend on its batch, so the same
seed gives the same numbers, bit for bit, for any chunking and any scheduler.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..build import actuator_model, controllers_from_config, plant_profile, profile_from_config
from ..config import as_config
from ..exceptions import ConfigError
from ..experiments import _step_grid
from ..model.sensors import Sensors
from ..params import Config
from ..profile import Profile, scaled_profile
from ..sim import StepSignal, StepSpec, simulate
from .executor import Scheduler, parse_scheduler, run_chunks

__all__ = [
    "METRICS",
    "PARAMETERS",
    "MonteCarloStudy",
    "draw_factors",
    "montecarlo_study",
    "sample_models",
    "sample_step_metrics",
]

PARAMETERS = ("I_m", "R_m", "g_m", "profile_scale", "friction", "remanence", "delay_samples")
"""Factors a sample draws, in column order; ``[uncertainty] <name>_rel`` sets each spread
(``delay_samples`` is the reading delay itself, a whole number of samples, not a factor)."""
NOMINAL = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0)
"""The nominal value of each of :data:`PARAMETERS`."""
METRICS = ("rise_time_s", "settling_time_s", "overshoot_pct", "steady_state_error_Nm", "ok")
"""Per-scenario figures, in the order of the last axis of :attr:`MonteCarloStudy.metrics`."""
_UNITS = {"rise_time_s": "s", "settling_time_s": "s", "overshoot_pct": "%",
          "steady_state_error_Nm": "Nm"}  # fmt: skip


def draw_factors(config: Config, n_samples: int, seed: int) -> np.ndarray:
    """Factors on the nominal parameters, shape ``(n_samples, len(PARAMETERS))``.

    Uniform: ``1 + rel U(-1, 1)``; normal: ``1 + rel N(0, 1)`` truncated at 3 standard
    deviations (the section's checks keep every factor positive).

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", overrides=["uncertainty.I_m_rel=0.1"])
    >>> f = draw_factors(cfg, 1000, seed=1)
    >>> f.shape, bool(f[:, 0].min() >= 0.9), bool(np.all(f[:, 1:6] == 1.0)), float(f[0, 6])
    ((1000, 7), True, True, 0.0)

    The first four factors come from ``default_rng(seed)``, friction and remanence from
    ``default_rng([seed, 1])``, the delay from ``default_rng([seed, 2])``: adding a parameter
    did not change the draws of the others.
    """
    u = config.uncertainty
    rel = np.array([u.I_m_rel, u.R_m_rel, u.g_m_rel, u.profile_scale_rel])
    extra = np.array([u.friction_rel, u.remanence_rel])
    z = _standard(u.distribution, np.random.default_rng(seed), (n_samples, rel.size))
    z2 = _standard(u.distribution, np.random.default_rng([seed, 1]), (n_samples, extra.size))
    delay = np.random.default_rng([seed, 2]).integers(0, u.delay_samples_max + 1, n_samples)
    factors = 1.0 + np.concatenate([rel, extra]) * np.concatenate([z, z2], axis=1)
    return np.column_stack([factors, delay.astype(float)])


def _standard(distribution: str, rng: np.random.Generator, shape) -> np.ndarray:
    if distribution == "uniform":
        return rng.uniform(-1.0, 1.0, shape)
    return np.clip(rng.standard_normal(shape), -3.0, 3.0)


def sample_models(config: Config, factors: np.ndarray, profile: Profile | None = None):
    """The actuator of each sample: the config's whole composition (drive, friction, gearbox,
    load, sensors, the ``[plant]`` spring) with ``I_m``, ``R_m``, ``g_m`` (and a current loop's
    back-EMF constant, which is ``g_m``), the Coulomb and Stribeck torques and the spring torque
    (``profile_scale x remanence^2``) scaled by the sample's factors, and the sensors' reading
    delay set to the sample's ``delay_samples``.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", ["friction.tau_s_Nm=0.03"])
    >>> m = sample_models(cfg, np.array([[1.1, 1.0, 0.9, 1.2, 1.5, 1.0, 0.0]]))[0]
    >>> type(m.friction).__name__, round(m.motor.g_m / cfg.actuator.g_m, 6)
    ('StribeckFriction', 0.9)
    >>> round(m.friction.tau_s, 6)
    0.045
    """
    profile = profile if profile is not None else profile_from_config(config)
    base = actuator_model(config, spring=plant_profile(config, profile))
    models = []
    for f in np.asarray(factors, dtype=float).tolist():
        f = [*f, *NOMINAL[len(f) :]]  # an older run's factors: the later ones nominal
        drive = base.drive
        if hasattr(drive, "k_e"):
            drive = dataclasses.replace(drive, k_e=drive.k_e * f[2])
        friction = dataclasses.replace(base.friction, R_m=base.friction.R_m * f[1])
        if hasattr(friction, "tau_c"):
            friction = dataclasses.replace(friction, tau_c=friction.tau_c * f[4],
                                           tau_s=friction.tau_s * f[4])  # fmt: skip
        sensors = base.sensors
        if f[6] > 0:
            sensors = (
                dataclasses.replace(sensors, delay_samples=int(f[6]))
                if isinstance(sensors, Sensors)
                else Sensors(delay_samples=int(f[6]))
            )
        models.append(base.replace(
            motor=dataclasses.replace(base.motor, I_m=base.motor.I_m * f[0],
                                      g_m=base.motor.g_m * f[2]),
            friction=friction, drive=drive, sensors=sensors,
            spring=scaled_profile(base.spring, f[3] * f[5] ** 2)))  # fmt: skip
    return models


def sample_step_metrics(config: Config, factors: np.ndarray) -> np.ndarray:
    """The step study of each sample: ``(n_samples, n_labels, len(METRICS))``.

    One compiled batch of ``n_samples x controllers x levels`` scenarios; labels are
    controller-major (:func:`_labels`). ``ok`` is 1 for a scenario that settled inside the run
    without leaving the spring's range or diverging, else 0 (its times are then NaN).
    """
    profile = profile_from_config(config)
    ctrls = list(controllers_from_config(config, config.step.controllers, profile=profile).values())
    lv = np.asarray(config.step.levels_Nm, dtype=float)
    n, S = factors.shape[0], len(ctrls) * lv.shape[0]
    models = sample_models(config, factors, profile)
    batch_ctrls = [c for c in ctrls for _ in range(lv.shape[0])]
    dt, n_steps, t_step = _step_grid(config, batch_ctrls)
    tau_from, tau_to = np.tile(lv[:, 0], n * len(ctrls)), np.tile(lv[:, 1], n * len(ctrls))
    sim = simulate(
        [m for m in models for _ in range(S)], batch_ctrls * n,
        StepSignal(tau_from, tau_to, t_step), n_steps=n_steps, dt=dt, n_scenarios=n * S,
        record=(), step=StepSpec(t_step, tau_from, tau_to), method=config.simulation.method,
    )  # fmt: skip
    f = sim.step
    size = np.abs(tau_to - tau_from)
    with np.errstate(invalid="ignore"):
        ok = (~sim.nonfinite & ~sim.hit_range_limit & np.isfinite(f["settling_time_s"])
              & (f["tail_error"] <= 0.5 * size))  # fmt: skip
    out = np.stack([f["rise_time_s"], f["settling_time_s"], f["overshoot_pct"],
                    f["steady_state_error"], ok.astype(float)], axis=-1)  # fmt: skip
    out[~ok, :2] = np.nan
    return out.reshape(n, S, len(METRICS))


def _labels(config: Config) -> list[tuple[str, float, float]]:
    lv = np.asarray(config.step.levels_Nm, dtype=float)
    return [(c, float(a), float(b)) for c in config.step.controllers for a, b in lv]


@dataclass(frozen=True)
class MonteCarloStudy:
    """Samples, their factors and their step metrics, with the run's provenance."""

    factors: np.ndarray
    """Factors on the nominal parameters, ``(n_samples, len(PARAMETERS))``."""
    metrics: np.ndarray
    """``(n_samples, n_labels, len(METRICS))``."""
    labels: tuple[tuple[str, float, float], ...]
    """``(controller, tau_from, tau_to)`` of each label."""
    config: Config
    seed: int
    scheduler: str
    chunks: int
    """Chunks of the run (all of them, resumed or not)."""
    chunks_resumed: int
    """Chunks found finished on disk and not run again."""
    runtime_s: float
    metric_names: tuple[str, ...] = METRICS
    """Names of the last axis of :attr:`metrics`."""

    @property
    def n_samples(self) -> int:
        return self.factors.shape[0]

    def varied(self) -> list[str]:
        """Parameters with a spread."""
        u = self.config.uncertainty
        spread = {p: getattr(u, f"{p}_rel", 0.0) for p in PARAMETERS}
        spread["delay_samples"] = u.delay_samples_max
        return [p for p in PARAMETERS if spread[p] > 0]

    def passes(self) -> np.ndarray:
        """Per sample and label: the scenario settled and meets every ``[uncertainty]`` limit."""
        u, m = self.config.uncertainty, self.metrics
        with np.errstate(invalid="ignore"):
            return ((m[..., 4] == 1.0) & (m[..., 2] <= u.max_overshoot_pct)
                    & (m[..., 1] <= u.max_settling_time_s)
                    & (np.abs(m[..., 3]) <= u.max_steady_state_error_Nm))  # fmt: skip

    def sensitivity(self) -> dict[str, dict[str, float]]:
        """Spearman rank correlation of each varied parameter with each metric, the largest in
        magnitude over the labels: ``{metric: {parameter: rho}}``."""
        from scipy.stats import rankdata

        out: dict[str, dict[str, float]] = {}
        for j, metric in enumerate(METRICS[:4]):
            row = {}
            for p in self.varied():
                x = rankdata(self.factors[:, PARAMETERS.index(p)])
                best = 0.0
                for s in range(len(self.labels)):
                    y = self.metrics[:, s, j]
                    keep = np.isfinite(y)
                    if keep.sum() < 3 or np.ptp(y[keep]) == 0:
                        continue
                    rho = float(np.corrcoef(x[keep], rankdata(y[keep]))[0, 1])
                    best = rho if abs(rho) > abs(best) else best
                row[p] = best
            out[metric] = dict(sorted(row.items(), key=lambda kv: -abs(kv[1])))
        return out

    def distributions(self) -> list[dict[str, Any]]:
        """Per label: mean, standard deviation and 5/50/95 % quantiles of each metric, yield."""
        rows, passes = [], self.passes()
        for s, (ctrl, a, b) in enumerate(self.labels):
            row: dict[str, Any] = {"controller": ctrl, "tau_from_Nm": a, "tau_to_Nm": b}
            for j, metric in enumerate(METRICS[:4]):
                v = self.metrics[:, s, j]
                v = v[np.isfinite(v)]
                stats = (np.mean(v), np.std(v), *np.quantile(v, [0.05, 0.5, 0.95])) if v.size \
                    else (np.nan,) * 5  # fmt: skip
                for name, x in zip(("mean", "sd", "p5", "p50", "p95"), stats, strict=True):
                    row[f"{metric}_{name}"] = float(x)
            row["settled_pct"] = 100.0 * float(np.mean(self.metrics[:, s, 4]))
            row["yield_pct"] = 100.0 * float(np.mean(passes[:, s]))
            rows.append(row)
        return rows

    def yield_pct(self) -> float:
        """Samples whose every scenario meets the limits [%]."""
        return 100.0 * float(np.mean(np.all(self.passes(), axis=1)))

    def sample_rows(self) -> tuple[list[str], np.ndarray]:
        """``samples.csv``: one row per sample, its factors and every metric of every label."""
        head = ["sample", *(f"{p}_factor" for p in PARAMETERS)]
        for ctrl, a, b in self.labels:
            head += [f"{ctrl}_{a:g}to{b:g}Nm_{m}" for m in METRICS]
        body = np.column_stack([np.arange(self.n_samples), self.factors,
                                self.metrics.reshape(self.n_samples, -1)])  # fmt: skip
        return head, body

    def summary(self) -> dict[str, Any]:
        u = self.config.uncertainty
        sens = self.sensitivity()
        return {
            "config_name": self.config.name,
            "n_samples": self.n_samples,
            "n_scenarios": self.n_samples * len(self.labels),
            "seed": self.seed,
            "scheduler": self.scheduler,
            "chunks": self.chunks,
            "chunks_resumed": self.chunks_resumed,
            "runtime_s": self.runtime_s,
            "uncertainty": u.to_dict(),
            "varied": self.varied(),
            "yield_pct": self.yield_pct(),
            "limits": {
                "max_overshoot_pct": u.max_overshoot_pct,
                "max_settling_time_s": u.max_settling_time_s,
                "max_steady_state_error_Nm": u.max_steady_state_error_Nm,
            },
            "distributions": self.distributions(),
            "sensitivity": sens,
            "most_sensitive": {m: next(iter(r), None) for m, r in sens.items()},
        }

    def headline(self) -> str:
        most = self.summary()["most_sensitive"]
        return (f"{self.n_samples} samples x {len(self.labels)} steps: yield "
                f"{self.yield_pct():.1f} % against the limits; settling time moves most with "
                f"{most['settling_time_s'] or 'nothing (no spread)'}")  # fmt: skip

    def plot(self):
        from ..plotting.montecarlo import plot_montecarlo

        return plot_montecarlo(self)


class _ChunkStore:
    """Finished chunks of one run on disk (``chunk_NNNNNN.npy`` beside a ``run.json`` key)."""

    def __init__(self, directory: Path, key: dict[str, Any], resume: bool) -> None:
        self.directory = directory
        marker = directory / "run.json"
        text = json.dumps(key, sort_keys=True)
        if directory.exists() and not (resume and marker.is_file()
                                       and marker.read_text() == text):  # fmt: skip
            shutil.rmtree(directory)
        directory.mkdir(parents=True, exist_ok=True)
        marker.write_text(text)

    def path(self, i: int) -> Path:
        return self.directory / f"chunk_{i:06d}.npy"

    def done(self, n: int) -> list[int]:
        return [i for i in range(n) if self.path(i).is_file()]

    def save(self, i: int, result: np.ndarray) -> None:
        tmp = self.directory / f".chunk_{i:06d}.{os.getpid()}.tmp.npy"
        np.save(tmp, result)
        os.replace(tmp, self.path(i))

    def load(self, i: int) -> np.ndarray:
        return np.load(self.path(i))

    def remove(self) -> None:
        shutil.rmtree(self.directory, ignore_errors=True)


def _run_key(config: Config, n_samples: int, seed: int) -> dict[str, Any]:
    text = json.dumps(config.to_dict(), sort_keys=True, default=str)
    return {"config": hashlib.sha256(text.encode()).hexdigest(), "n_samples": n_samples,
            "seed": seed, "chunk_samples": config.uncertainty.chunk_samples}  # fmt: skip


def montecarlo_study(
    config: Config | str,
    n_samples: int,
    *,
    seed: int = 0,
    scheduler: str | Scheduler = "local",
    store: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> MonteCarloStudy:
    """Run the step study over ``n_samples`` draws of the plant's parameters.

    Parameters
    ----------
    config : Config, or a config path or shipped name
        ``[uncertainty]`` (spreads, limits, chunk size), the step levels and controllers.
    n_samples : int
        Samples, >= 1.
    seed : int
        Seed of the draw: the same seed gives the same results for any scheduler.
    scheduler : str or Scheduler
        ``"local"``, ``"local:N"`` or ``"tcp://HOST:PORT"`` (:func:`.executor.parse_scheduler`).
    store : path, optional
        Folder where finished chunks are kept while the run lasts; default a temporary one.
        It is removed when the run completes.
    resume : bool
        Keep the chunks found in ``store`` from an interrupted run of the same config, sample
        count and seed (else they are discarded).
    progress : callable, optional
        ``progress(done, total)`` after each chunk [chunks].

    Returns
    -------
    MonteCarloStudy

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", overrides=["uncertainty.I_m_rel=0.2",
    ...                                           "experiments.step.controllers=['gs']"])
    >>> st = montecarlo_study(cfg, 16, seed=3)
    >>> st.metrics.shape, st.summary()["most_sensitive"]["rise_time_s"]
    ((16, 3, 5), 'I_m')
    """
    started = time.perf_counter()
    config = as_config(config)
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
        raise ConfigError("samples", f"{n_samples!r} is not a positive integer", ">= 1",
                          "argument")  # fmt: skip
    sched = scheduler if isinstance(scheduler, Scheduler) else parse_scheduler(scheduler)
    if config.uncertainty.delay_samples_max > 0 and not config.controller.sampled:
        raise ConfigError("uncertainty.delay_samples_max",
                          f"{config.uncertainty.delay_samples_max} delays the readings of a "
                          "continuous controller ([controller] sampled = false)",
                          "0, or a sampled controller",
                          config.origin("uncertainty.delay_samples_max"))  # fmt: skip
    if config.uncertainty.friction_rel > 0 and config.friction.tau_s_Nm == 0:
        raise ConfigError("uncertainty.friction_rel",
                          f"{config.uncertainty.friction_rel:g} spreads a friction the config "
                          "does not have ([friction] tau_s_Nm = 0)",
                          "0, or [friction] tau_c_Nm / tau_s_Nm above 0",
                          config.origin("uncertainty.friction_rel"))  # fmt: skip
    factors = draw_factors(config, int(n_samples), seed)
    sample_models(config, factors[:1])  # refuse a composition that cannot run, before running
    size = config.uncertainty.chunk_samples
    edges = [*range(0, n_samples, size), n_samples]
    chunks = [(config, factors[a:b]) for a, b in itertools.pairwise(edges)]
    if store is None:
        import tempfile

        store = Path(tempfile.mkdtemp(prefix="nsea-mc-")) / "chunks"
    box = _ChunkStore(Path(store), _run_key(config, int(n_samples), seed), resume)
    done = box.done(len(chunks))
    todo = [i for i in range(len(chunks)) if i not in set(done)]
    finished = [len(done)]

    def on_done(i: int, result: np.ndarray) -> None:
        box.save(i, result)
        finished[0] += 1
        if progress is not None:
            progress(finished[0], len(chunks))

    run_chunks(sample_step_metrics, chunks, sched, on_done, todo=todo)
    metrics = np.concatenate([box.load(i) for i in range(len(chunks))], axis=0)
    box.remove()
    return MonteCarloStudy(
        factors=factors, metrics=metrics, labels=tuple(_labels(config)), config=config,
        seed=seed, scheduler=sched.describe(), chunks=len(chunks), chunks_resumed=len(done),
        runtime_s=time.perf_counter() - started,
    )  # fmt: skip
