"""State filters: online (causal) filters for control loops; zero-phase filters offline."""

from .base import OnlineFilter, check_filter, is_affine
from .offline import butter_sos, derivative, edge_samples, zero_phase
from .online import (
    Butterworth,
    CutLowPass,
    FilterMatrices,
    KalmanFilter,
    LinearFilter,
    LowPass,
    NoFilter,
)
from .registry import (
    FILTERS,
    FilterEntry,
    available_filters,
    filter_entry,
    make_filter,
    register_filter,
)
from .ukf import UnscentedKalmanFilter

__all__ = ["FILTERS", "Butterworth", "CutLowPass", "FilterEntry", "FilterMatrices",
           "KalmanFilter", "LinearFilter", "LowPass", "NoFilter", "OnlineFilter",
           "UnscentedKalmanFilter", "available_filters", "butter_sos", "check_filter",
           "derivative", "edge_samples", "filter_entry", "is_affine", "make_filter",
           "register_filter", "zero_phase"]
