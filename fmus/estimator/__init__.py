"""The estimator FMU: the continuous extended Kalman filter of eqs 34-39."""
