"""MuJoCo humanoid, training field and automatic training platform."""
