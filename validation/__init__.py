"""Cross-validation of the analytic and MuJoCo models."""
