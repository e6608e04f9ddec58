"""Measurement model: what a dynamometer and a wattmeter make of the true curves.

Real cards carry load-cell noise, gain and offset errors, quantization and 100-250
samples per cycle, with the position from an inclinometer (accelerometer, filtered) or
reconstructed from a crank (proximity) switch; motor power comes from a wattmeter that
samples at a few tens of Hz behind an averaging filter.  :func:`measure_card` and
:func:`measure_power` apply such a sensor to simulated curves, seeded and reproducible.
Every setting that is not given is drawn from a realistic range with the seed, so a
training set spans the sensors found in the field.

Sensor models
-------------
Load (:class:`CardSensor`), in the order a real channel applies them:

1. the cell: ``F_c = (1 + e_g) F + e_0 FS + v(t)`` with gain error ``e_g`` (calibration),
   offset ``e_0`` of the full scale ``FS`` (the next standard cell rating above the peak
   load: 10, 15, ... 100 klb; zero drift with temperature and the clamp's seating) and
   ``v(t) = a_v FS sin(2 pi f_v t + phi)``, the small fast ripple a real cell picks up
   besides the rod load: vibration of the unit's structure (walking beam, horsehead and
   samson post modes of a few Hz, excited by the gears and belts) and electrical pick-up
   aliased by the slow sampling; ``a_v`` 0-0.4 % of FS, ``f_v`` 2-12 Hz;
2. the amplifier's first-order low-pass (bandwidth 5-30 Hz), run on the continuous
   (finely sampled) signal before the sampling, so it is also the anti-alias filter;
   its gain at frequency ``f`` is ``1 / sqrt(1 + (f / f_c)^2)``;
3. sampling at ``n_samples`` instants uniform in time over the cycle (the recorders'
   fixed sizes: 200 or 250 points per stroke on most cards, 100-250 on the rest);
4. white noise ``load_noise_fs`` x FS (electronics), one card in ten
   (:data:`SPIKE_SHARE`) 1-3 electrical spikes (single samples, 1-5 % of FS);
5. ADC quantization to ``load_bits`` bits of FS, then the *recorded* resolution of the
   controller or file (``load_resolution_N``: 0 none, 10 N, 10 lb or 100 N: the 0.1 kN
   steps of many field records).

Position: ``"ideal"`` (a linear transducer: small noise), ``"inclinometer"`` (beam-mounted
inclinometer: scale error, first-order lag of ``inclinometer_tau_s``, noise),
``"crank_switch"`` (one pulse per stroke near the bottom, within +-3 % of the cycle;
position synthesised as ``S/2 (1 - cos(2 pi t / T))`` from the nameplate stroke, so the
unit's real kinematics are lost, as with real crank-switch cards) or ``"accelerometer"``
(a polished-rod accelerometer integrated twice: gain error, white noise
``accel_noise_ms2``, a bias that drifts linearly by ``accel_drift_ms2`` over the cycle;
the integration is made periodic, as the instruments do, by removing the mean
acceleration and velocity over the cycle, so a constant bias is removed exactly and the
drift leaves the cubic ``b1 (t^3/6 - T t^2/4 + T^2 t/12)`` (``b1`` = drift / ``T``) and the
noise a random error of RMS ``sigma (T / 2 pi)^2 sqrt(2 sum_k k^-4 / n)``).  Every
position is then rounded to ``position_resolution_m`` (0, 1 mm, 0.1 in or 1 cm as
recorded).

Power (:class:`PowerSensor`): sampling at ``rate_Hz``, a first-order averaging filter of
``tau_s`` (true-RMS / wattmeter integration), gain error, white noise and quantization.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rodpump.errors import ParameterError, check_int, check_range

#: standard load-cell ratings [N] (25-100 klb)
LOAD_CELL_FS_N = tuple(k * 4448.2216152605 for k in (10, 15, 20, 25, 30, 40, 50, 60, 75, 100))
POSITION_SOURCES = ("ideal", "inclinometer", "crank_switch", "accelerometer")
#: recorded load resolutions [N]: none, 10 N, 10 lb, 100 N (0.1 kN)
LOAD_RESOLUTIONS_N = (0.0, 10.0, 44.482216152605, 100.0)
#: recorded position resolutions [m]: none, 1 mm, 0.1 in, 1 cm
POSITION_RESOLUTIONS_M = (0.0, 0.001, 0.00254, 0.01)
#: share of cards with electrical spikes on the load channel (1-3 samples, 1-5 % FS)
SPIKE_SHARE = 0.1


@dataclass(frozen=True)
class CardSensor:
    """Dynamometer settings; ``None`` fields are drawn from realistic ranges with the seed.

    Parameters
    ----------
    n_samples : int or None  Samples per cycle (200 with probability 0.4, 250 with 0.3,
        else 100-250) [-].
    position_source : str or None  ``"ideal"``, ``"inclinometer"``, ``"crank_switch"`` or
        ``"accelerometer"`` (drawn 0.15, 0.35, 0.2, 0.3).
    load_noise_fs : float or None  Load noise standard deviation / full scale (0.0005-0.003) [-].
    load_gain_error : float or None  Relative gain error (+-3 %: calibration) [-].
    load_offset_fs : float or None  Offset / full scale (+-2 %: zero drift of a clamped
        horseshoe or beam-mounted cell with temperature, seating and the clamp) [-].
    load_bits : int or None  ADC resolution (10-16 bits) [-].
    load_bandwidth_Hz : float or None  Load channel low-pass corner (5-30 Hz) [Hz].
    inclinometer_tau_s : float or None  Inclinometer filter lag (0.02-0.15 s) [s].
    position_noise_m : float or None  Position noise standard deviation [m].
    load_spikes : int or None  Electrical spikes on the load channel (single samples of
        1-5 % of FS; drawn 1-3 on one card in ten, :data:`SPIKE_SHARE`, else 0) [-].
    load_resolution_N : float or None  Recorded load resolution (one of
        :data:`LOAD_RESOLUTIONS_N`; 0: none beyond the ADC) [N].
    position_resolution_m : float or None  Recorded position resolution (one of
        :data:`POSITION_RESOLUTIONS_M`) [m].
    vibration_fs : float or None  Amplitude of the fast ripple (structure vibration,
        pick-up) / full scale (0-0.004) [-].
    vibration_Hz : float or None  Its frequency (2-12 Hz) [Hz].
    accel_noise_ms2 : float or None  Accelerometer white noise per sample (0.002-0.03) [m/s^2].
    accel_drift_ms2 : float or None  Accelerometer bias change over the cycle (+-0.02) [m/s^2].
    accel_gain_error : float or None  Accelerometer relative gain error (+-2 %) [-].
    """

    n_samples: int | None = None
    position_source: str | None = None
    load_noise_fs: float | None = None
    load_gain_error: float | None = None
    load_offset_fs: float | None = None
    load_bits: int | None = None
    load_bandwidth_Hz: float | None = None
    inclinometer_tau_s: float | None = None
    position_noise_m: float | None = None
    load_spikes: int | None = None
    load_resolution_N: float | None = None
    position_resolution_m: float | None = None
    vibration_fs: float | None = None
    vibration_Hz: float | None = None
    accel_noise_ms2: float | None = None
    accel_drift_ms2: float | None = None
    accel_gain_error: float | None = None

    def resolved(self, rng: np.random.Generator) -> CardSensor:
        """All fields filled (random ones drawn from ``rng`` in a fixed order)."""
        u_n = rng.uniform()
        n_any = int(rng.integers(100, 251))
        draws = dict(
            n_samples=200 if u_n < 0.4 else (250 if u_n < 0.7 else n_any),
            position_source=str(rng.choice(POSITION_SOURCES, p=[0.15, 0.35, 0.2, 0.3])),
            load_noise_fs=float(rng.uniform(5e-4, 3e-3)),
            load_gain_error=float(rng.uniform(-0.03, 0.03)),
            load_offset_fs=float(rng.uniform(-0.02, 0.02)),
            load_bits=int(rng.choice([10, 12, 12, 14, 16])),
            load_bandwidth_Hz=float(rng.uniform(5.0, 30.0)),
            inclinometer_tau_s=float(rng.uniform(0.02, 0.15)),
            position_noise_m=float(rng.uniform(0.0, 0.004)),
            load_spikes=int(rng.integers(1, 4)) if rng.uniform() < SPIKE_SHARE else 0,
            load_resolution_N=float(rng.choice(LOAD_RESOLUTIONS_N)),
            position_resolution_m=float(rng.choice(POSITION_RESOLUTIONS_M)),
            vibration_fs=float(rng.uniform(0.0, 0.004)),
            vibration_Hz=float(rng.uniform(2.0, 12.0)),
            accel_noise_ms2=float(rng.uniform(0.002, 0.03)),
            accel_drift_ms2=float(rng.uniform(-0.02, 0.02)),
            accel_gain_error=float(rng.uniform(-0.02, 0.02)),
        )
        kw = {k: (getattr(self, k) if getattr(self, k) is not None else v)
              for k, v in draws.items()}
        out = CardSensor(**kw)
        out.validate()
        return out

    def validate(self):
        if self.n_samples is not None:
            check_int("n_samples", self.n_samples, 16, 100000)
        if self.position_source is not None and self.position_source not in POSITION_SOURCES:
            raise ParameterError(f"position_source = {self.position_source!r} must be one of "
                                 f"{', '.join(POSITION_SOURCES)}")
        for nm, lo, hi in (("load_noise_fs", 0.0, 0.1), ("load_gain_error", -0.2, 0.2),
                           ("load_offset_fs", -0.1, 0.1), ("load_bandwidth_Hz", 0.1, 1e4),
                           ("inclinometer_tau_s", 0.0, 2.0), ("position_noise_m", 0.0, 0.5),
                           ("load_resolution_N", 0.0, 1e4), ("position_resolution_m", 0.0, 0.1),
                           ("vibration_fs", 0.0, 0.1), ("vibration_Hz", 0.0, 1e4),
                           ("accel_noise_ms2", 0.0, 10.0), ("accel_drift_ms2", -10.0, 10.0),
                           ("accel_gain_error", -0.2, 0.2)):
            v = getattr(self, nm)
            if v is not None:
                check_range(nm, v, lo, hi)
        if self.load_bits is not None:
            check_range("load_bits", self.load_bits, 6, 24)
        if self.load_spikes is not None:
            check_int("load_spikes", self.load_spikes, 0, 20)


@dataclass(frozen=True)
class MeasuredCard:
    """A measured dynamometer card (one cycle, equally spaced in time)."""

    t_s: np.ndarray          #: sample times from the start of the cycle [s]
    position_m: np.ndarray   #: measured polished rod position [m]
    load_N: np.ndarray       #: measured polished rod load [N]
    sensor: CardSensor       #: the settings used (all resolved)
    full_scale_N: float      #: load-cell rating [N]


@dataclass(frozen=True)
class PowerSensor:
    """Wattmeter settings; ``None`` fields are drawn from realistic ranges with the seed.

    Parameters
    ----------
    rate_Hz : float or None  Sampling rate (5-100 Hz) [Hz].
    tau_s : float or None  Averaging filter time constant (0.02-0.3 s) [s].
    noise_frac : float or None  Noise standard deviation / rated power (0.001-0.01) [-].
    gain_error : float or None  Relative gain error (+-2 %) [-].
    bits : int or None  Resolution over 1.5 x the peak [-].
    """

    rate_Hz: float | None = None
    tau_s: float | None = None
    noise_frac: float | None = None
    gain_error: float | None = None
    bits: int | None = None

    def resolved(self, rng: np.random.Generator) -> PowerSensor:
        draws = dict(rate_Hz=float(rng.choice([5.0, 10.0, 20.0, 25.0, 50.0, 100.0])),
                     tau_s=float(rng.uniform(0.02, 0.3)), noise_frac=float(rng.uniform(1e-3, 1e-2)),
                     gain_error=float(rng.uniform(-0.02, 0.02)), bits=int(rng.choice([10, 12, 16])))
        kw = {k: (getattr(self, k) if getattr(self, k) is not None else v)
              for k, v in draws.items()}
        out = PowerSensor(**kw)
        out.validate()
        return out

    def validate(self):
        for nm, lo, hi in (("rate_Hz", 0.1, 1e5), ("tau_s", 0.0, 10.0), ("noise_frac", 0.0, 0.2),
                           ("gain_error", -0.2, 0.2)):
            v = getattr(self, nm)
            if v is not None:
                check_range(nm, v, lo, hi)
        if self.bits is not None:
            check_range("bits", self.bits, 6, 24)


@dataclass(frozen=True)
class MeasuredPower:
    """Measured motor power (and current) samples."""

    t_s: np.ndarray        #: sample times [s]
    power_W: np.ndarray    #: measured active power [W]
    current_A: np.ndarray | None  #: measured RMS current [A] (if given)
    sensor: PowerSensor


def _as_curve(name, a, n=None):
    try:
        x = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} is not a numeric array") from None
    if x.ndim != 1 or x.size < 4:
        raise ParameterError(f"{name} must be a 1-D array of at least 4 samples, got shape "
                             f"{x.shape}")
    if n is not None and x.size != n:
        raise ParameterError(f"{name} has {x.size} samples, expected {n} (same as position)")
    if not np.all(np.isfinite(x)):
        raise ParameterError(f"{name} contains non-finite values")
    return x


def _lowpass_periodic(x, dt, tau):
    """First-order low-pass ``tau dy/dt = x - y`` of a periodic signal, in its periodic
    steady state (the filter runs over the signal twice) [-]."""
    from scipy.signal import lfilter

    if tau <= 0:
        return x.copy()
    a = dt / (tau + dt)
    b_, a_ = [a], [1.0, a - 1.0]
    _, zf = lfilter(b_, a_, x, zi=[(1.0 - a) * x[0]])
    y, _ = lfilter(b_, a_, x, zi=zf)
    return y


def lowpass_gain(f_Hz, f_c_Hz):
    """Gain of a first-order low-pass of corner ``f_c_Hz`` at ``f_Hz``:
    ``1 / sqrt(1 + (f / f_c)^2)`` [-]."""
    return 1.0 / math.sqrt(1.0 + (float(f_Hz) / float(f_c_Hz)) ** 2)


def quantize(y, step):
    """``y`` rounded to multiples of ``step`` (``step <= 0``: unchanged) [unit of y]."""
    if step <= 0:
        return np.asarray(y, float).copy()
    return np.round(np.asarray(y, float) / step) * step


def periodic_second_derivative(x, T):
    """``d^2 x / dt^2`` of one periodic cycle sampled uniformly (``x.size`` samples over
    the period ``T`` [s]), by the FFT (Nyquist term dropped) [unit of x / s^2]."""
    n = x.size
    X = np.fft.rfft(np.asarray(x, float))
    w = 2 * math.pi * np.fft.rfftfreq(n, T / n)
    D = -(w**2) * X
    if n % 2 == 0:
        D[-1] = 0.0
    return np.fft.irfft(D, n)


def integrate_twice_periodic(a, T):
    """Position from one cycle of acceleration, as a periodic record is integrated: the
    mean acceleration and the mean velocity over the cycle removed (both must vanish on
    a periodic motion), i.e. ``X_k = -A_k / w_k^2`` for every harmonic ``k >= 1``; zero
    mean [m for a in m/s^2, T in s]."""
    n = a.size
    A = np.fft.rfft(np.asarray(a, float))
    w = 2 * math.pi * np.fft.rfftfreq(n, T / n)
    X = np.zeros_like(A)
    X[1:] = -A[1:] / w[1:] ** 2
    if n % 2 == 0:
        X[-1] = 0.0
    return np.fft.irfft(X, n)


def measure_card(position_m, load_N, t_s=None, *, seed: int = 0,
                 sensor: CardSensor | None = None) -> MeasuredCard:
    """Measured version of one cycle of a surface card.

    Parameters
    ----------
    position_m, load_N : array
        True polished rod position [m] and load [N] over one cycle.
    t_s : array, optional
        Sample times [s] (default: equally spaced over one 1 s cycle... times are only
        used to resample uniformly and to scale the filters).
    seed : int
        Seed of the random sensor settings and noise.
    sensor : CardSensor, optional
        Fixed settings; missing ones are drawn with the seed.

    Returns
    -------
    MeasuredCard
    """
    x = _as_curve("position_m", position_m)
    F = _as_curve("load_N", load_N, x.size)
    if t_s is None:
        t = np.linspace(0.0, 1.0, x.size)
    else:
        t = _as_curve("t_s", t_s, x.size)
        if not np.all(np.diff(t) > 0):
            raise ParameterError("t_s must be strictly increasing")
    rng = np.random.default_rng([int(seed), 61])
    s = (sensor or CardSensor()).resolved(rng)
    T = float(t[-1] - t[0])
    if T <= 0:
        raise ParameterError("t_s spans no time")
    n = int(s.n_samples)
    tm = t[0] + T * np.arange(n) / n
    xs = np.interp(tm, t, x)
    Fs = np.interp(tm, t, F)
    dt = T / n
    # load channel: the cell (gain, offset), the amplifier's low-pass, noise, spikes, ADC
    fs = next((c for c in LOAD_CELL_FS_N if c >= 1.15 * np.max(np.abs(Fs))), 1.5 * np.max(np.abs(Fs)))
    Fm = (1.0 + s.load_gain_error) * Fs + s.load_offset_fs * fs
    Fm = Fm + rng.normal(0.0, s.load_noise_fs * fs, n)
    f_c = s.load_bandwidth_Hz
    Fm = _lowpass_periodic(Fm, dt, 1.0 / (2 * math.pi * f_c))
    # the fast ripple of the structure / pick-up, through the same filter in closed form
    # (so it is exact whatever the sampling): gain 1/sqrt(1 + (f/f_c)^2), lag atan(f/f_c)
    ph_v = rng.uniform(0.0, 2 * math.pi)
    if s.vibration_fs > 0:
        r = s.vibration_Hz / f_c
        Fm = Fm + s.vibration_fs * fs * lowpass_gain(s.vibration_Hz, f_c) * np.sin(
            2 * math.pi * s.vibration_Hz * (tm - t[0]) + ph_v - math.atan(r))
    if s.load_spikes:
        # electrical spikes of the cable or the telemetry: single-sample outliers
        k = rng.integers(0, n, int(s.load_spikes))
        Fm[k] += rng.choice([-1.0, 1.0], k.size) * rng.uniform(0.01, 0.05, k.size) * fs
    Fm = quantize(Fm, fs / 2 ** int(s.load_bits))
    Fm = quantize(Fm, s.load_resolution_N)
    # position channel
    S = float(np.ptp(xs))
    x0 = float(xs.min())
    if s.position_source == "crank_switch":
        # the switch fires near the bottom of the stroke (its target sits within a few
        # degrees of crank angle of the bottom dead centre: up to +-3 % of the cycle)
        i0 = int(np.argmin(xs))
        ph = 2 * math.pi * (((np.arange(n) - i0) % n) / n + rng.uniform(-0.03, 0.03))
        S_n = S * (1.0 + rng.uniform(-0.01, 0.01))  # nameplate stroke
        xm = x0 + 0.5 * S_n * (1.0 - np.cos(ph))
    elif s.position_source == "inclinometer":
        xm = x0 + (1.0 + rng.uniform(-0.01, 0.01)) * _lowpass_periodic(xs - x0, dt,
                                                                         s.inclinometer_tau_s)
    elif s.position_source == "accelerometer":
        acc = (1.0 + s.accel_gain_error) * periodic_second_derivative(xs, T)
        acc = acc + s.accel_drift_ms2 * (tm - t[0] - 0.5 * T) / T
        acc = acc + rng.normal(0.0, s.accel_noise_ms2, n)
        xi = integrate_twice_periodic(acc, T)
        xm = x0 + xi - xi.min()
    else:
        xm = xs.copy()
    xm = xm + rng.normal(0.0, s.position_noise_m, n)
    xm = quantize(xm, s.position_resolution_m)
    return MeasuredCard(t_s=tm - t[0], position_m=xm, load_N=Fm, sensor=s, full_scale_N=float(fs))


def measure_power(t_s, power_W, current_A=None, *, seed: int = 0,
                  sensor: PowerSensor | None = None, rated_power_W: float | None = None
                  ) -> MeasuredPower:
    """Measured motor power (and current) from the simulated curves.

    Parameters
    ----------
    t_s, power_W : array  True time [s] and active power [W] (one or more cycles).
    current_A : array, optional  True RMS stator current [A].
    seed : int  Seed of the sensor settings and noise.
    sensor : PowerSensor, optional  Fixed settings; missing ones drawn with the seed.
    rated_power_W : float, optional  Scale of the noise (default: the peak |power|) [W].

    Returns
    -------
    MeasuredPower
    """
    t = _as_curve("t_s", t_s)
    if not np.all(np.diff(t) > 0):
        raise ParameterError("t_s must be strictly increasing")
    P = _as_curve("power_W", power_W, t.size)
    I = _as_curve("current_A", current_A, t.size) if current_A is not None else None
    rng = np.random.default_rng([int(seed), 62])
    s = (sensor or PowerSensor()).resolved(rng)
    dt_true = float(np.median(np.diff(t)))
    dt = 1.0 / s.rate_Hz
    if dt < dt_true:
        raise ParameterError(f"rate_Hz = {s.rate_Hz:g} Hz exceeds the rate of the curve "
                             f"{1.0 / dt_true:.4g} Hz; allowed range (0, {1.0 / dt_true:.4g}] Hz")
    scale = float(rated_power_W) if rated_power_W else float(np.max(np.abs(P)))
    scale = max(scale, 1.0)
    # the averaging filter acts on the continuous signal, then it is sampled
    def chain(y, sc):
        yf = _lowpass_periodic(y, dt_true, s.tau_s)
        tm = t[0] + np.arange(int(math.floor((t[-1] - t[0]) / dt)) + 1) * dt
        ys = np.interp(tm, t, yf)
        ys = (1.0 + s.gain_error) * ys + rng.normal(0.0, s.noise_frac * sc, ys.size)
        q = 3.0 * sc / 2 ** int(s.bits)
        return tm, np.round(ys / q) * q
    tm, Pm = chain(P, scale)
    Im = None
    if I is not None:
        _, Im = chain(I, max(float(np.max(np.abs(I))), 1e-3))
    return MeasuredPower(t_s=tm, power_W=Pm, current_A=Im, sensor=s)
