"""Speed of the slip detector: streaming us/call and batch samples/s.

Each figure is measured against a baseline timed in the same run on the same
data: a plain numpy predict/update loop of the same filter (streaming) and
filterpy's KalmanFilter (streaming and batch). ``slipguard bench`` calls
:func:`run`. Targets (issue 3): <= 1 us per streaming call, >= 20 M samples/s
for the batch steady-state path.
"""

from __future__ import annotations

import time

import numpy as np

from slipguard.bench.common import BenchRow

from slipguard.estimation.detector import SlipDetector, detect
from slipguard.estimation.kalman import steady_state
from slipguard.estimation.stick_model import discretise, stick_model
from slipguard.scenario import Contact

__all__ = ["run"]


def _data(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    ft = 0.8 + 0.004 * rng.standard_normal(n)
    fn = 2.0 + 0.004 * rng.standard_normal(n)
    base = 0.002 * np.sin(2 * np.pi * 3.0 * t)
    return {"t": t, "ft": ft, "fn": fn, "base": base}


def _numpy_loop(d: dict[str, np.ndarray], contact: Contact) -> float:
    """Seconds per sample of a plain numpy steady-state predict/update loop."""
    model = stick_model(contact)
    dm = discretise(model, 1e-3, np.array([10.0, 10.0]))
    _, K, _ = steady_state(dm.F, dm.C, dm.Q, 0.004**2)
    x = np.zeros(model.n)
    ft, xb = d["ft"], d["base"]
    t0 = time.perf_counter()
    prev = xb[0]
    for i in range(len(ft)):
        vb = (xb[i] - prev) * 1e3
        x = dm.F @ x + dm.B @ np.array([prev, vb])
        e = ft[i] - (dm.C @ x + dm.D @ np.array([xb[i], vb]))
        x = x + K * e
        prev = xb[i]
    return (time.perf_counter() - t0) / len(ft)


def _filterpy(d: dict[str, np.ndarray], contact: Contact) -> float:
    """Seconds per sample of filterpy's KalmanFilter on the same model."""
    from filterpy.kalman import KalmanFilter

    model = stick_model(contact)
    dm = discretise(model, 1e-3, np.array([10.0, 10.0]))
    kf = KalmanFilter(dim_x=model.n, dim_z=1)
    kf.F, kf.Q, kf.H, kf.R = dm.F, dm.Q, dm.C[None, :], np.array([[0.004**2]])
    ft = d["ft"]
    t0 = time.perf_counter()
    for i in range(len(ft)):
        kf.predict()
        kf.update(ft[i])
    return (time.perf_counter() - t0) / len(ft)


def _streaming(d: dict[str, np.ndarray], contact: Contact, repeat: int) -> float:
    best = np.inf
    ft, fn, xb = d["ft"].tolist(), d["fn"].tolist(), d["base"].tolist()
    for _ in range(repeat):
        det = SlipDetector(contact, 1000.0, mu=0.588, noise=0.004)
        update = det.update
        update(ft[0], fn[0], xb[0])
        t0 = time.perf_counter()
        for i in range(1, len(ft)):
            update(ft[i], fn[i], xb[i])
        best = min(best, (time.perf_counter() - t0) / (len(ft) - 1))
    return best


def _batch(d: dict[str, np.ndarray], contact: Contact, repeat: int) -> float:
    detect(d, contact, mu=0.588, noise=0.004)  # compile
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        detect(d, contact, mu=0.588, noise=0.004)
        best = min(best, time.perf_counter() - t0)
    return len(d["t"]) / best


def run(quick: bool = False) -> list[BenchRow]:
    """Streaming and batch speed of the detector against baselines measured here.

    Parameters
    ----------
    quick : bool
        Fewer samples and repeats (a smoke run).
    """
    contact = Contact()
    small = _data(20_000 if quick else 100_000)
    big = _data(1_000_000 if quick else 5_000_000)
    repeat = 2 if quick else 5
    s_us = 1e6 * _streaming(small, contact, repeat)
    numpy_us = 1e6 * _numpy_loop(_data(5_000 if quick else 20_000), contact)
    b_rate = _batch(big, contact, repeat) / 1e6
    rows = [
        BenchRow("detector streaming update", s_us, "us/call", numpy_us, "numpy predict/update loop",
                 numpy_us / s_us, "<= 1 us/call", s_us <= 1.0),
    ]  # fmt: skip
    try:
        fp_us = 1e6 * _filterpy(_data(5_000 if quick else 20_000), contact)
    except ImportError:  # filterpy is a test-only dependency
        return [*rows, BenchRow("detector batch detect", b_rate, "M samples/s", target=">= 20 M samples/s",
                                met=b_rate >= 20.0)]  # fmt: skip
    return [
        *rows,
        BenchRow("detector streaming update", s_us, "us/call", fp_us, "filterpy KalmanFilter predict+update",
                 fp_us / s_us, "<= 1 us/call", s_us <= 1.0),
        BenchRow("detector batch detect", b_rate, "M samples/s", 1.0 / fp_us, "filterpy KalmanFilter",
                 b_rate * fp_us, ">= 20 M samples/s", b_rate >= 20.0),
    ]  # fmt: skip
