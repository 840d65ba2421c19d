"""The time-domain objective term of a tuning problem: ``quantity = "ride"``.

A ride term is the rms acceleration of named outputs over a few short seeded random tracks,
simulated on the model as it is (nonlinear elements included: the HSLDS mount's stiffness
varies with amplitude, so a frequency-domain objective on its linearisation does not hold).
For each seed r a track is synthesised (:func:`railsym.simulate.synthesize_track`, the seed as
given), the model runs over it at ``speed_kmh`` by the fixed-step RK4 of
:mod:`railsym.ride_integrator` for ``settle_s`` + ``record_s`` s, and the term's value for
output k is

    v_k = (1/n_seeds) Σ_r rms_k,r          (m/s², or weighted m/s² with ``weighting``)

``rms_k,r`` is the rms (mean removed) of the record after the run-in. With ``band_hz`` or
``weighting`` it is the band-limited, frequency-weighted rms of the record, by Parseval on its
DFT (:func:`railsym.ride_integrator.spectral_rms_weights`). ``weighting = "Wb"`` multiplies by
the same |W(f)|² that a psd term's ``weighting`` uses (:func:`railsym.comfort.power_weighting`).

The whole simulation is one CasADi expression of the parameter vector
(:class:`railsym.ride_integrator.RideRMS`), so the solver gets the exact gradient (AD through
every RK4 step). The step is fixed when the problem is bound, at the start design (so the
objective is smooth in the design variables); :meth:`RideTerm.step_error` re-checks it at the
result. Parameters that move the track inputs cannot be design variables.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import welch

from ..comfort.power_weighting import power_weighting
from ..errors import InputError
from ..ride_integrator import RideRMS, check_inputs_fixed, integrate_track
from ..simulate import TrackRealisation, synthesize_track, track_band_m
from ..stability import with_speed
from .objectives import output_matrix
from .problem import ObjectiveSpec

__all__ = ["RideTerm"]

#: Axis of the model inputs each irregularity drives (:func:`railsym.ride_integrator.sample_track_inputs`).
_AXIS = {"vertical": "z", "alignment": "y"}


class RideTerm:
    """The seed-mean rms of the outputs' accelerations over seeded tracks (a ``[[objective]]``
    with ``quantity = "ride"``), built fully in its constructor.

    Parameters
    ----------
    model : railsym.model.Model
    spec : ObjectiveSpec
    p_ref : (n_p,) parameters of the start design (SI); the step is chosen and verified there
    speed_ms : float, optional
        The scenario's speed (m/s); default the term's ``speed_kmh``.
    moving : sequence of (name, p)
        Parameter vectors with each design variable moved: none may move the track inputs.

    Attributes
    ----------
    outputs : tuple of str, the output names
    rms : RideRMS, the CasADi function p -> (n_seeds, n_out) rms
    error_estimate : float, the step-doubling error estimate at ``p_ref``
    """

    norm = "rms"

    def __init__(self, model, spec: ObjectiveSpec, p_ref, speed_ms: float | None = None, moving=()):
        self.model, self.spec = model, spec
        self.band = spec.band_hz
        where = spec.where
        self.psi, self.outputs = output_matrix(model, spec.outputs, where, p_ref)
        self.speed = float(speed_ms if speed_ms is not None else spec.speed_kmh / 3.6)
        axes = tuple(model.input_axes)
        if not axes:
            raise InputError(f"{where}: model {model.name!r} has no track inputs; a ride term needs them")
        odd = sorted({a for a in axes if a not in _AXIS.values()})
        if odd:
            raise InputError(f"{where}: model {model.name!r} has inputs of axis {odd[0]!r}; a ride term drives "
                             "axes z (vertical) and y (alignment) only")
        kinds = spec.irregularities or tuple(k for k, a in _AXIS.items() if a in axes)
        for k in kinds:
            if _AXIS[k] not in axes:
                raise InputError(f"{where} irregularities: {k!r} needs inputs of axis {_AXIS[k]!r}; model "
                                 f"{model.name!r} has none")
        self.irregularities = tuple(kinds)
        p_ref = self.at_speed(np.asarray(p_ref, dtype=float))
        try:
            check_inputs_fixed(model, p_ref, moving)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
        x_in = np.asarray(model.input_positions(p_ref), dtype=float)
        length = self.speed * (spec.settle_s + spec.record_s) + float(x_in.max() - x_in.min()) + 10.0
        try:
            tracks = [self._track(length, seed) for seed in spec.seeds]
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
        weight = None if spec.weighting is None else (lambda f: power_weighting(spec.weighting, f))
        shortest = spec.shortest_wavelength_m or track_band_m(spec.spectrum)[0]
        self.rms = RideRMS(model, p_ref, tracks, self.speed, spec.record_s, self.psi, settle_s=spec.settle_s,
                           fs=spec.fs, band_hz=spec.band_hz, power_weight=weight, shortest_wavelength_m=shortest,
                           tol=spec.step_tolerance)
        self.error_estimate = self.rms.error_estimate

    def _track(self, length: float, seed: int) -> TrackRealisation:
        tr = synthesize_track(length, self.spec.spectrum, seed)
        zero = np.zeros_like(tr.vertical)
        return TrackRealisation(tr.s, tr.vertical if "vertical" in self.irregularities else zero,
                                tr.alignment if "alignment" in self.irregularities else zero,
                                tr.spectrum, tr.seed, tr.band_m)

    def at_speed(self, P):
        """P with the model's speed parameter set to the term's speed (numpy (..., n_p) or CasADi)."""
        if isinstance(P, np.ndarray):
            return with_speed(self.model, P, self.speed, require=False)
        name = self.model.speed_parameter
        if name is None:
            return P
        i = self.model.parameters.index(name)
        import casadi as ca

        e = np.zeros(len(self.model.parameters))
        e[i] = 1.0
        return P - ca.DM(e) * P[i] + ca.DM(e) * self.speed

    def numpy_values(self, P) -> np.ndarray:
        """(..., n_out) seed-mean rms of parameter vectors P (..., n_p)."""
        return self.rms(self.at_speed(np.asarray(P, dtype=float))).mean(axis=-2)

    def casadi_values(self, p):
        """(n_out, 1) seed-mean rms, a CasADi expression of the parameter vector ``p``."""
        import casadi as ca

        R = self.rms.casadi(self.at_speed(p))
        return (ca.sum1(R) / R.size1()).T

    def norms(self, P, f_hz=None, refine: bool = False, q=None):
        """(values (n_out,), frequencies (n_out,) all NaN): the reporting interface of the grid terms."""
        v = self.numpy_values(P)
        return v, np.full(v.shape, np.nan)

    def record(self, p) -> np.ndarray:
        """(n_samples, n_out) output accelerations after the run-in on the first seed at the design
        ``p`` (the term's fixed step; m/s², unweighted), sampled at ``spec.fs``."""
        r = self.rms
        run = integrate_track(self.model, self.at_speed(np.asarray(p, dtype=float)), r.tracks[0], r.speed_ms,
                              r.duration_s, r.fs, settle_s=r.settle_s, substeps=r.substeps, tol=np.inf,
                              error_dofs=r.error_dofs, backend="vm")
        keep = (run.t >= r.settle_s - 1e-12) & (run.t > 0)  # the samples RideRMS reads
        return run.qdd[keep] @ self.psi.T

    def record_psd(self, p) -> tuple[np.ndarray, np.ndarray]:
        """(f_hz, (n_f, n_out) one-sided PSD) of :meth:`record` by Welch's method (scipy.signal,
        Hann, 4 segments), inside the term's band when it has one: a figure's view of the term."""
        a = self.record(p)
        f, S = welch(a, fs=self.spec.fs, nperseg=max(8, a.shape[0] // 4), axis=0)
        keep = f > 0 if self.band is None else (f >= self.band[0]) & (f <= self.band[1])
        return f[keep], S[keep]

    def step_error(self, p) -> float:
        """The step-doubling error estimate of the fixed step at the design ``p`` (first seed)."""
        return self.rms.step_error(self.at_speed(np.asarray(p, dtype=float)))
