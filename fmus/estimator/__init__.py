"""The estimator FMUs: the continuous extended Kalman filter of eqs 34-39 and the adaptive EKF."""
