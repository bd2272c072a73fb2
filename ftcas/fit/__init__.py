"""Parameter identification: internal parameters from FTire-style user-level data, on top of the rigs.

:mod:`.identify` runs the fit (design variables, data, weighted least squares, conflicts, files);
:mod:`.sensitivity` holds the exact derivatives of the static and modal rig results through the model.
"""
from .identify import DATA, DESIGN_VARIABLES, FitError, FitResult, fit, read_for_fit, rig_data, write_fitted

__all__ = ["DATA", "DESIGN_VARIABLES", "FitError", "FitResult", "fit", "read_for_fit", "rig_data", "write_fitted"]
