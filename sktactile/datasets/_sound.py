"""Microphone signal synthesised from simulation events (16 kHz, float32).

Sources, all driven by quantities recorded at each physics step:

- *impacts*: impulses of the content on the end walls (joint-limit forces) and between
  gummies (contact forces) excite damped bottle/content modes (two-pole resonators);
- *sliding*: band-limited noise whose envelope follows the content's sliding speed (the
  gurgle of water and slurry, the hiss of flowing rice, grains as sparse clicks);
- *wrist motor*: a hum at 120 Hz with harmonics and a broadband whir, both following the
  wrist speed; identical in form for all contents, as the paper notes of the robot's noise;
- a faint microphone noise floor.

The timbre (mode frequencies, decay, noise band, gains) is a property of each content
(``ContentModel.sound``). Deterministic for a given seed.
"""

import numpy as np

AUDIO_RATE = 16000


def _resonator_bank(excitation, modes_hz, decay_s, rate):
    from scipy.signal import lfilter

    out = np.zeros_like(excitation)
    for k, f in enumerate(modes_hz):
        r = np.exp(-1.0 / (decay_s * rate))
        w = 2 * np.pi * f / rate
        b = [1.0 - r]
        a = [1.0, -2 * r * np.cos(w), r * r]
        out += lfilter(b, a, excitation) / (1 + k)
    return out


def _band_noise(rng, n, band_hz, rate):
    from scipy.signal import butter, sosfilt

    lo, hi = band_hz
    sos = butter(2, [lo, min(hi, 0.45 * rate)], btype="bandpass", fs=rate, output="sos")
    return sosfilt(sos, rng.standard_normal(n))


def synthesize_audio(events, sound, *, step_s, n_samples, rng, rate=AUDIO_RATE):
    """Microphone samples from per-step events.

    Parameters
    ----------
    events : ndarray, shape (n_steps, 4)
        Per physics step: wall impulse (N s), gummy impulse (N s), content sliding speed
        (m/s), wrist speed (rad/s).
    sound : dict
        Timbre of the content (``ContentModel.sound``).
    step_s : float
        Physics time step.
    n_samples : int
        Length of the output.
    rng : numpy.random.Generator

    Returns
    -------
    audio : ndarray of float32, shape (n_samples,)
    """
    events = np.asarray(events, dtype=float)
    n_steps = events.shape[0]
    t_step = (np.arange(n_steps) + 1) * step_s
    t = np.arange(n_samples) / rate
    out = np.zeros(n_samples)

    # impacts: each step's impulse placed at a random instant inside the step
    impulse = sound.get("impact", 0.0) * events[:, 0] + sound.get("impact", 0.0) * events[:, 1]
    if np.any(impulse > 0):
        exc = np.zeros(n_samples)
        idx = ((t_step - rng.uniform(0, step_s, n_steps)) * rate).astype(int)
        ok = (idx >= 0) & (idx < n_samples) & (impulse > 0)
        np.add.at(exc, idx[ok], impulse[ok] * 40.0)
        out += _resonator_bank(exc, sound["modes_hz"], sound["decay_s"], rate)

    # sliding content: slosh noise (amplitude ~ speed^1.5) and granular hiss with clicks
    speed = np.interp(t, t_step, events[:, 2])
    if sound.get("slosh", 0.0) > 0:
        env = sound["slosh"] * 0.6 * np.clip(speed, 0, None) ** 1.5
        out += env * _band_noise(rng, n_samples, sound["noise_band_hz"], rate)
    if sound.get("grain", 0.0) > 0:
        env = sound["grain"] * 0.25 * np.clip(speed, 0, None)
        hiss = _band_noise(rng, n_samples, sound["noise_band_hz"], rate)
        clicks = (rng.random(n_samples) < np.clip(speed * 0.05, 0, 0.2)).astype(float)
        clicks *= rng.standard_normal(n_samples)
        out += env * hiss + sound["grain"] * 0.5 * _band_noise_like(clicks, sound, rate)

    # wrist motor: common to all contents
    w = np.interp(t, t_step, events[:, 3])
    hum = sum(np.sin(2 * np.pi * 120.0 * h * t + rng.uniform(0, 2 * np.pi)) / h
              for h in (1, 2, 3))
    out += 0.004 * w * hum
    out += 0.002 * w * _band_noise(rng, n_samples, (800.0, 3000.0), rate)

    out += 2e-4 * rng.standard_normal(n_samples)
    return out.astype(np.float32)


def _band_noise_like(x, sound, rate):
    from scipy.signal import butter, sosfilt

    lo, hi = sound["noise_band_hz"]
    sos = butter(2, [lo, min(hi, 0.45 * rate)], btype="bandpass", fs=rate, output="sos")
    return sosfilt(sos, x)
