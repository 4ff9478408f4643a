"""The names users see, pinned: the key paths of ``run(scene).to_dict()`` (the JSON of
``scalebeam run --json``) and the columns of a sweep's results, in their order, for the
built-in scenes and a few effect combinations of every load kind.

The expectations were recorded from the code before the result schema
(``results/schema.py``) existed and are written here as literals, so a change of a name,
of a key's place or of a column's order fails here.  The values are pinned as well: every
column of the sweep at the scene's own point equals the run's scalar it names, bit for bit
(``PAIRS``, also recorded), and a few numbers are written out, reproduced to the precision
they are computed to (a NumPy or SciPy release may move their last digits).
"""
import math

import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.sweeps.driver import sweep

FLUID = ["bending", "scales", "fluid"]
KV = ["bending", "scales", "kelvin_voigt"]
#: name -> (scene, the sweep's small grid, whether it differentiates)
CASES = {
    "default": ("default", {"eta": [4.0, 5.0]}, True),
    "dry": ("dry", {"eta": [4.0, 5.0]}, False),
    "ramp_carreau": ("ramp_carreau", {"eta": [4.0, 5.0]}, False),
    "sine": ("sine", {"eta": [4.0, 5.0]}, True),
    "free": ({"effects": FLUID, "fluid": {"model": "newtonian"},
              "load": {"kind": "free", "amplitude": 0.15, "periods": 3}},
             {"amplitude": [0.15]}, False),
    "sine_dry": ({"effects": ["bending", "scales"],
                  "load": {"kind": "sine", "omega_ratio": 1.0}},
                 {"eta": [4.0, 5.0]}, False),
    "sine_kelvin_voigt": ({"effects": KV, "beam": {"tau_B": 0.01},
                           "load": {"kind": "sine", "omega_ratio": 1.0}},
                          {"omega_ratio": [0.5, 1.0]}, False),
    "ramp_kelvin_voigt": ({"effects": KV, "beam": {"tau_B": 0.01},
                           "load": {"kind": "ramp"}}, {"eta": [4.0, 5.0]}, False),
    "ramp_never_engaged": ({"effects": FLUID, "scales": {"theta0_deg": 60.0},
                            "load": {"kind": "ramp"}}, {"eta": [4.0, 5.0]}, False),
    "sine_never_engaged": ({"effects": FLUID, "scales": {"theta0_deg": 60.0},
                            "load": {"kind": "sine", "omega_ratio": 1.0}},
                           {"eta": [4.0, 5.0]}, False),
    "ramp_bending_only": ({"effects": ["bending"],
                           "load": {"kind": "ramp", "psi_end": 0.15}},
                          {"psi_end": [0.1, 0.15]}, False),
}

#: the key paths of run(scene).to_dict() in their order (an empty mapping is a leaf; the
#: parameters' entries are left out: no load builds them)
RUN_PATHS = {
    'default': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'load.psidot', 'psi', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_fluid', 'U_el', 'psi_engage', 'psi_lock',
        'errors.W_D', 'errors.RED', 'errors.beta', 'errors.W_D_parts.fluid',
        'error_estimate', 'W_D', 'RED', 'beta', 'W_D_parts.fluid', 'converged',
        'assumptions', 'parameters', 'defaults_applied', 'ignored.beam.b', 'notes',
        'model_effects', 'backend', 'rtol'],
    'dry': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'psi', 'Mbar', 'Mbar_bending',
        'Mbar_scales', 'U_el', 'psi_engage', 'psi_lock', 'errors', 'error_estimate',
        'converged', 'assumptions', 'parameters', 'defaults_applied', 'ignored.beam.b',
        'notes', 'model_effects', 'backend', 'rtol'],
    'ramp_carreau': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'load.psidot', 'psi', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_fluid', 'U_el', 'psi_engage', 'psi_lock',
        'errors.W_D', 'errors.RED', 'errors.beta', 'errors.W_D_parts.fluid',
        'error_estimate', 'W_D', 'RED', 'beta', 'W_D_parts.fluid', 'converged',
        'assumptions', 'parameters', 'defaults_applied', 'ignored.beam.b', 'notes',
        'model_effects', 'backend', 'rtol'],
    'sine': [
        'scene', 'effects', 'load.kind', 'load.amplitude', 'load.omega_ratio', 'load.omega',
        'load.cycles', 'load.period', 't', 't_over_Tn', 'psi', 'psidot', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_fluid', 'W_D_t', 'omega_n', 'T_n',
        'errors.W_quarter', 'errors.RED_quarter', 'errors.RED_cycle', 'errors.W_D_t',
        'errors.W_D_parts.fluid', 'errors.W_cycle', 'errors.U_max', 'errors.loss_factor',
        'errors.zeta_eq', 'errors.SDC', 'errors.M_storage', 'errors.M_loss',
        'errors.tan_delta', 'errors.W_parts.fluid', 'error_estimate', 'U_el', 'W_cycle',
        'U_max', 'loss_factor', 'zeta_eq', 'SDC', 'M_storage', 'M_loss', 'tan_delta',
        'W_parts.fluid', 'psi_engage', 'psi_lock', 't_engage', 'W_quarter', 'RED_quarter',
        'RED_cycle', 'W_D_parts.fluid', 'converged', 'assumptions', 'parameters',
        'defaults_applied', 'ignored.beam.b', 'notes', 'model_effects', 'backend', 'rtol'],
    'free': [
        'scene', 'effects', 'load.kind', 'load.amplitude', 'load.periods', 'load.modes',
        'load.rtol', 't', 't_over_Tn', 'psi_mid', 'psi_mode_1', 'E_kinetic', 'E_stored',
        'E_dissipated', 'omega_n', 'T_n', 'peaks.t', 'peaks.psi_mid', 'amplitude.positive',
        'amplitude.negative', 'log_decrement.positive', 'log_decrement.negative',
        'zeta.positive', 'zeta.negative', 'frequency.positive', 'frequency.negative',
        'frequency_over_omega_n.positive', 'frequency_over_omega_n.negative',
        'asymmetry.zeta_positive_mean', 'asymmetry.zeta_negative_mean',
        'asymmetry.zeta_ratio', 'asymmetry.zeta_relative_difference',
        'asymmetry.frequency_ratio', 'energy_error', 'quadrature_error', 'panels',
        'rhs_evaluations', 'modes', 'psi_engage', 'psi_lock', 'quasi_static.cycles',
        'quasi_static.explanation', 'errors.peaks.t', 'errors.peaks.psi_mid',
        'errors.amplitude.positive', 'errors.amplitude.negative', 'errors.zeta.positive',
        'errors.zeta.negative', 'errors.frequency.positive', 'errors.frequency.negative',
        'error_estimate', 'converged', 'assumptions',
        'parameters', 'defaults_applied', 'ignored.beam.b', 'notes', 'model_effects',
        'backend', 'rtol'],
    'sine_dry': [
        'scene', 'effects', 'load.kind', 'load.amplitude', 'load.omega_ratio', 'load.omega',
        'load.cycles', 'load.period', 't', 't_over_Tn', 'psi', 'psidot', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'omega_n', 'T_n', 'errors.W_cycle', 'errors.U_max',
        'errors.loss_factor', 'errors.zeta_eq', 'errors.SDC', 'errors.M_storage',
        'errors.M_loss', 'errors.tan_delta', 'error_estimate', 'U_el', 'W_cycle', 'U_max',
        'loss_factor', 'zeta_eq', 'SDC', 'M_storage', 'M_loss', 'tan_delta', 'W_parts',
        'psi_engage', 'psi_lock', 't_engage', 'converged', 'assumptions', 'parameters',
        'defaults_applied', 'ignored.beam.b', 'notes', 'model_effects', 'backend', 'rtol'],
    'sine_kelvin_voigt': [
        'scene', 'effects', 'load.kind', 'load.amplitude', 'load.omega_ratio', 'load.omega',
        'load.cycles', 'load.period', 't', 't_over_Tn', 'psi', 'psidot', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_kelvin_voigt_bending',
        'Mbar_kelvin_voigt_scales', 'W_D_t', 'omega_n', 'T_n', 'errors.W_quarter',
        'errors.RED_quarter', 'errors.RED_cycle', 'errors.W_D_t',
        'errors.W_D_parts.kelvin_voigt_bending', 'errors.W_D_parts.kelvin_voigt_scales',
        'errors.W_cycle', 'errors.U_max', 'errors.loss_factor', 'errors.zeta_eq',
        'errors.SDC', 'errors.M_storage', 'errors.M_loss', 'errors.tan_delta',
        'errors.W_parts.kelvin_voigt_bending', 'errors.W_parts.kelvin_voigt_scales',
        'error_estimate', 'U_el', 'W_cycle', 'U_max', 'loss_factor', 'zeta_eq', 'SDC',
        'M_storage', 'M_loss', 'tan_delta', 'W_parts.kelvin_voigt_bending',
        'W_parts.kelvin_voigt_scales', 'psi_engage', 'psi_lock', 't_engage', 'W_quarter',
        'RED_quarter', 'RED_cycle', 'W_D_parts.kelvin_voigt_bending',
        'W_D_parts.kelvin_voigt_scales', 'converged', 'assumptions', 'parameters',
        'defaults_applied', 'ignored.beam.b', 'notes', 'model_effects', 'backend', 'rtol'],
    'ramp_kelvin_voigt': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'load.psidot', 'psi', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_kelvin_voigt_bending',
        'Mbar_kelvin_voigt_scales', 'U_el', 'psi_engage', 'psi_lock', 'errors.W_D',
        'errors.RED', 'errors.beta', 'errors.W_D_parts.kelvin_voigt_bending',
        'errors.W_D_parts.kelvin_voigt_scales', 'error_estimate', 'W_D', 'RED', 'beta',
        'W_D_parts.kelvin_voigt_bending', 'W_D_parts.kelvin_voigt_scales', 'converged',
        'assumptions', 'parameters', 'defaults_applied', 'ignored.beam.b', 'notes',
        'model_effects', 'backend', 'rtol'],
    'ramp_never_engaged': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'load.psidot', 'psi', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_fluid', 'U_el', 'psi_engage', 'psi_lock',
        'errors.W_D', 'errors.RED', 'errors.beta', 'errors.W_D_parts.fluid',
        'error_estimate', 'W_D', 'RED', 'beta', 'W_D_parts.fluid', 'converged',
        'assumptions', 'parameters', 'defaults_applied', 'ignored.beam.b', 'notes',
        'model_effects', 'backend', 'rtol'],
    'sine_never_engaged': [
        'scene', 'effects', 'load.kind', 'load.amplitude', 'load.omega_ratio', 'load.omega',
        'load.cycles', 'load.period', 't', 't_over_Tn', 'psi', 'psidot', 'Mbar',
        'Mbar_bending', 'Mbar_scales', 'Mbar_fluid', 'W_D_t', 'omega_n', 'T_n',
        'errors.W_quarter', 'errors.RED_quarter', 'errors.RED_cycle', 'errors.W_D_t',
        'errors.W_D_parts.fluid', 'errors.W_cycle', 'errors.U_max', 'errors.loss_factor',
        'errors.zeta_eq', 'errors.SDC', 'errors.M_storage', 'errors.M_loss',
        'errors.tan_delta', 'errors.W_parts.fluid', 'error_estimate', 'U_el', 'W_cycle',
        'U_max', 'loss_factor', 'zeta_eq', 'SDC', 'M_storage', 'M_loss', 'tan_delta',
        'W_parts.fluid', 'psi_engage', 'psi_lock', 'W_quarter', 'RED_quarter', 'RED_cycle',
        'W_D_parts.fluid', 'converged', 'assumptions', 'parameters', 'defaults_applied',
        'ignored.beam.b', 'notes', 'model_effects', 'backend', 'rtol'],
    'ramp_bending_only': [
        'scene', 'effects', 'load.kind', 'load.psi_end', 'psi', 'Mbar', 'Mbar_bending',
        'U_el', 'errors', 'error_estimate', 'converged', 'assumptions', 'parameters',
        'defaults_applied', 'ignored.beam.b', 'notes', 'model_effects', 'backend', 'rtol'],
}

#: the sweep's result columns in their order (the last point of each grid is the scene's)
COLUMNS = {
    'default': [
        'U_el', 'psi_engage', 'RED', 'W_D', 'beta', 'RED_error', 'W_D_error', 'converged',
        'W_D_fluid', 'dRED_deta', 'dW_D_deta', 'dU_el_deta'],
    'dry': [
        'U_el', 'psi_engage'],
    'ramp_carreau': [
        'U_el', 'psi_engage', 'RED', 'W_D', 'beta', 'RED_error', 'W_D_error', 'converged',
        'W_D_fluid'],
    'sine': [
        'omega_n', 'U_el', 'psi_engage', 'RED_quarter', 'RED_cycle', 'W_quarter', 'W_cycle',
        'RED_quarter_error', 'RED_cycle_error', 'converged', 'W_cycle_error', 'U_max',
        'U_max_error', 'loss_factor', 'loss_factor_error', 'zeta_eq', 'zeta_eq_error',
        'SDC', 'SDC_error', 'M_storage', 'M_storage_error', 'M_loss', 'M_loss_error',
        'tan_delta', 'tan_delta_error', 'W_cycle_fluid', 'dRED_quarter_deta',
        'dRED_cycle_deta', 'dW_quarter_deta', 'dW_cycle_deta', 'dU_el_deta',
        'dloss_factor_deta'],
    'free': [
        'zeta_positive', 'zeta_negative', 'frequency_positive', 'frequency_negative',
        'frequency_over_omega_n', 'energy_error', 'omega_n', 'converged'],
    'sine_dry': [
        'omega_n', 'U_el', 'psi_engage', 'W_cycle', 'W_cycle_error', 'U_max', 'U_max_error',
        'loss_factor', 'loss_factor_error', 'zeta_eq', 'zeta_eq_error', 'SDC', 'SDC_error',
        'M_storage', 'M_storage_error', 'M_loss', 'M_loss_error', 'tan_delta',
        'tan_delta_error', 'converged'],
    'sine_kelvin_voigt': [
        'omega_n', 'U_el', 'psi_engage', 'RED_quarter', 'RED_cycle', 'W_quarter', 'W_cycle',
        'RED_quarter_error', 'RED_cycle_error', 'converged', 'W_cycle_error', 'U_max',
        'U_max_error', 'loss_factor', 'loss_factor_error', 'zeta_eq', 'zeta_eq_error',
        'SDC', 'SDC_error', 'M_storage', 'M_storage_error', 'M_loss', 'M_loss_error',
        'tan_delta', 'tan_delta_error', 'W_cycle_kelvin_voigt_bending',
        'W_cycle_kelvin_voigt_scales'],
    'ramp_kelvin_voigt': [
        'U_el', 'psi_engage', 'RED', 'W_D', 'beta', 'RED_error', 'W_D_error', 'converged',
        'W_D_kelvin_voigt_bending', 'W_D_kelvin_voigt_scales'],
    'ramp_never_engaged': [
        'U_el', 'psi_engage', 'RED', 'W_D', 'beta', 'RED_error', 'W_D_error', 'converged',
        'W_D_fluid'],
    'sine_never_engaged': [
        'omega_n', 'U_el', 'psi_engage', 'RED_quarter', 'RED_cycle', 'W_quarter', 'W_cycle',
        'RED_quarter_error', 'RED_cycle_error', 'converged', 'W_cycle_error', 'U_max',
        'U_max_error', 'loss_factor', 'loss_factor_error', 'zeta_eq', 'zeta_eq_error',
        'SDC', 'SDC_error', 'M_storage', 'M_storage_error', 'M_loss', 'M_loss_error',
        'tan_delta', 'tan_delta_error', 'W_cycle_fluid'],
    'ramp_bending_only': [
        'U_el'],
}

#: column -> the run's key path holding the same number at the scene's point (a list of
#: cycles: its first); a sine scene that never engages is the one column left out: its run
#: judges convergence also on W_D(t), its sweep does not
PAIRS = {
    'default': {
        'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED': 'RED', 'W_D': 'W_D', 'beta':
        'beta', 'RED_error': 'errors.RED', 'W_D_error': 'errors.W_D', 'converged':
        'converged', 'W_D_fluid': 'W_D_parts.fluid'},
    'dry': {
        'U_el': 'U_el', 'psi_engage': 'psi_engage'},
    'ramp_carreau': {
        'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED': 'RED', 'W_D': 'W_D', 'beta':
        'beta', 'RED_error': 'errors.RED', 'W_D_error': 'errors.W_D', 'converged':
        'converged', 'W_D_fluid': 'W_D_parts.fluid'},
    'sine': {
        'omega_n': 'omega_n', 'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED_quarter':
        'RED_quarter', 'RED_cycle': 'RED_cycle', 'W_quarter': 'W_quarter', 'W_cycle':
        'W_cycle', 'RED_quarter_error': 'errors.RED_quarter', 'RED_cycle_error':
        'errors.RED_cycle', 'converged': 'converged', 'W_cycle_error': 'errors.W_cycle',
        'U_max': 'U_max', 'U_max_error': 'errors.U_max', 'loss_factor': 'loss_factor',
        'loss_factor_error': 'errors.loss_factor', 'zeta_eq': 'zeta_eq', 'zeta_eq_error':
        'errors.zeta_eq', 'SDC': 'SDC', 'SDC_error': 'errors.SDC', 'M_storage': 'M_storage',
        'M_storage_error': 'errors.M_storage', 'M_loss': 'M_loss', 'M_loss_error':
        'errors.M_loss', 'tan_delta': 'tan_delta', 'tan_delta_error': 'errors.tan_delta',
        'W_cycle_fluid': 'W_parts.fluid'},
    'free': {
        'zeta_positive': 'zeta.positive', 'zeta_negative': 'zeta.negative',
        'frequency_positive': 'frequency.positive', 'frequency_negative':
        'frequency.negative', 'frequency_over_omega_n': 'frequency_over_omega_n.positive',
        'energy_error': 'energy_error', 'omega_n': 'omega_n', 'converged': 'converged'},
    'sine_dry': {
        'omega_n': 'omega_n', 'U_el': 'U_el', 'psi_engage': 'psi_engage', 'W_cycle':
        'W_cycle', 'W_cycle_error': 'errors.W_cycle', 'U_max': 'U_max', 'U_max_error':
        'errors.U_max', 'loss_factor': 'loss_factor', 'loss_factor_error':
        'errors.loss_factor', 'zeta_eq': 'zeta_eq', 'zeta_eq_error': 'errors.zeta_eq',
        'SDC': 'SDC', 'SDC_error': 'errors.SDC', 'M_storage': 'M_storage',
        'M_storage_error': 'errors.M_storage', 'M_loss': 'M_loss', 'M_loss_error':
        'errors.M_loss', 'tan_delta': 'tan_delta', 'tan_delta_error': 'errors.tan_delta',
        'converged': 'converged'},
    'sine_kelvin_voigt': {
        'omega_n': 'omega_n', 'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED_quarter':
        'RED_quarter', 'RED_cycle': 'RED_cycle', 'W_quarter': 'W_quarter', 'W_cycle':
        'W_cycle', 'RED_quarter_error': 'errors.RED_quarter', 'RED_cycle_error':
        'errors.RED_cycle', 'converged': 'converged', 'W_cycle_error': 'errors.W_cycle',
        'U_max': 'U_max', 'U_max_error': 'errors.U_max', 'loss_factor': 'loss_factor',
        'loss_factor_error': 'errors.loss_factor', 'zeta_eq': 'zeta_eq', 'zeta_eq_error':
        'errors.zeta_eq', 'SDC': 'SDC', 'SDC_error': 'errors.SDC', 'M_storage': 'M_storage',
        'M_storage_error': 'errors.M_storage', 'M_loss': 'M_loss', 'M_loss_error':
        'errors.M_loss', 'tan_delta': 'tan_delta', 'tan_delta_error': 'errors.tan_delta',
        'W_cycle_kelvin_voigt_bending': 'W_parts.kelvin_voigt_bending',
        'W_cycle_kelvin_voigt_scales': 'W_parts.kelvin_voigt_scales'},
    'ramp_kelvin_voigt': {
        'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED': 'RED', 'W_D': 'W_D', 'beta':
        'beta', 'RED_error': 'errors.RED', 'W_D_error': 'errors.W_D', 'converged':
        'converged', 'W_D_kelvin_voigt_bending': 'W_D_parts.kelvin_voigt_bending',
        'W_D_kelvin_voigt_scales': 'W_D_parts.kelvin_voigt_scales'},
    'ramp_never_engaged': {
        'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED': 'RED', 'W_D': 'W_D', 'beta':
        'beta', 'RED_error': 'errors.RED', 'W_D_error': 'errors.W_D', 'converged':
        'converged', 'W_D_fluid': 'W_D_parts.fluid'},
    'sine_never_engaged': {
        'omega_n': 'omega_n', 'U_el': 'U_el', 'psi_engage': 'psi_engage', 'RED_quarter':
        'RED_quarter', 'RED_cycle': 'RED_cycle', 'W_quarter': 'W_quarter', 'W_cycle':
        'W_cycle', 'RED_quarter_error': 'errors.RED_quarter', 'RED_cycle_error':
        'errors.RED_cycle', 'W_cycle_error': 'errors.W_cycle', 'U_max': 'U_max',
        'U_max_error': 'errors.U_max', 'loss_factor': 'loss_factor', 'loss_factor_error':
        'errors.loss_factor', 'zeta_eq': 'zeta_eq', 'zeta_eq_error': 'errors.zeta_eq',
        'SDC': 'SDC', 'SDC_error': 'errors.SDC', 'M_storage': 'M_storage',
        'M_storage_error': 'errors.M_storage', 'M_loss': 'M_loss', 'M_loss_error':
        'errors.M_loss', 'tan_delta': 'tan_delta', 'tan_delta_error': 'errors.tan_delta',
        'W_cycle_fluid': 'W_parts.fluid'},
    'ramp_bending_only': {
        'U_el': 'U_el'},
}

#: numbers of the sweeps' first points, as the code computed them (NumPy backend)
NUMBERS = {
    ("default", "RED"): 0.08585735354835379,
    ("default", "W_D"): 0.010649764136215267,
    ("default", "W_D_error"): 4.2973916180948574e-14,
    ("default", "beta"): 10.647225993715407,
    ("default", "W_D_fluid"): 0.010649764136215267,
    ("sine", "loss_factor"): 0.006939137180699762,
    ("sine", "RED_cycle"): 0.04177835338448659,
    ("sine", "W_cycle_error"): 3.745680654105646e-15,
    ("sine", "W_cycle_fluid"): 0.004943810360416366,
    ("sine", "tan_delta"): 0.009341721376245041,
    ("free", "zeta_positive"): 0.004197853362295076,
    ("free", "energy_error"): 5.926628131050322e-10,
}


def key_paths(tree, prefix=""):
    out = []
    for k, v in tree.items():
        p = f"{prefix}{k}"
        if isinstance(v, dict) and v and k != "parameters":
            out += key_paths(v, p + ".")
        elif not p.startswith("parameters."):
            out.append(p)
    return out


def at(tree, path):
    for k in path.split("."):
        tree = tree[k]
    return tree[0] if isinstance(tree, list) else tree


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    src, vary, gradients = CASES[request.param]
    scene = load_scene(src)
    result = run(scene, backend="numpy").to_dict()
    swept = sweep(scene, vary, backend="numpy", workers=1, gradients=gradients)
    return request.param, result, swept


def test_the_run_keeps_its_keys_in_their_order(case):
    name, result, _ = case
    assert key_paths(result) == RUN_PATHS[name]


def test_the_sweep_keeps_its_columns_in_their_order(case):
    name, _, swept = case
    assert list(swept.results) == COLUMNS[name]


def test_the_sweep_at_the_scene_point_is_the_run_bit_for_bit(case):
    name, result, swept = case
    for column, path in PAIRS[name].items():
        x = np.asarray(swept.results[column]).ravel()[-1].item()
        y = at(result, path)
        if y is None:  # JSON's null: an infinite or undefined number
            assert not math.isfinite(x), (column, x)
        else:
            assert x == y, (column, path, x, y)


#: the scenes' relative tolerance of every integral (the default rtol)
RTOL = 1e-10
#: columns that are error estimates: their magnitude is what they say, while their digits
#: are rounding of O(1) sums and depend on the step sequence, which a NumPy or SciPy
#: release may change
ESTIMATES = {"W_D_error", "W_cycle_error", "energy_error"}


def reproduced(column, value, recorded):
    """Whether ``value`` reproduces ``recorded`` to the precision it is computed to."""
    if column in ESTIMATES:
        return 0.5 <= value / recorded <= 2.0
    if column.startswith("zeta_"):
        # zeta = ln(p_k/p_k+1)/(2 pi): a relative error rtol in each peak moves it by
        # rtol/pi absolute, rtol/(pi zeta) relative
        return abs(value - recorded) <= 2 * RTOL / math.pi
    # every value is an integral (or a ratio of two) computed to rtol
    return abs(value - recorded) <= 2 * RTOL * abs(recorded)


def test_the_recorded_numbers_are_reproduced(case):
    name, _, swept = case
    for (where, column), value in NUMBERS.items():
        if where == name:
            x = np.asarray(swept.results[column]).ravel()[0].item()
            assert reproduced(column, x, value), (column, x, value)


def test_the_reproduction_rule_refuses_a_changed_number():
    assert not reproduced("W_D", 0.0106497641, 0.010649764136215267 * (1 + 1e-9))
    assert not reproduced("energy_error", 3e-10 * 2.1, 3e-10)
    assert not reproduced("zeta_positive", 0.0042 + 1e-10, 0.0042)
    assert reproduced("RED", 0.08585735354835379 * (1 + 1e-11), 0.08585735354835379)
