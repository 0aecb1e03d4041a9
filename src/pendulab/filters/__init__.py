"""State filters: online (causal) filters for control loops; zero-phase filters offline."""

from .online import (
    Butterworth,
    FilterMatrices,
    KalmanFilter,
    LinearFilter,
    LowPass,
    NoFilter,
    make_filter,
)

__all__ = ["Butterworth", "FilterMatrices", "KalmanFilter", "LinearFilter", "LowPass",
           "NoFilter", "make_filter"]
