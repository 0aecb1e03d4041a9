"""State filters: online (causal) filters for control loops; zero-phase filters offline."""

from .offline import butter_sos, derivative, edge_samples, zero_phase
from .online import (
    FILTERS,
    Butterworth,
    FilterMatrices,
    KalmanFilter,
    LinearFilter,
    LowPass,
    NoFilter,
    make_filter,
)

__all__ = ["FILTERS", "Butterworth", "FilterMatrices", "KalmanFilter", "LinearFilter", "LowPass",
           "NoFilter", "butter_sos", "derivative", "edge_samples", "make_filter", "zero_phase"]
