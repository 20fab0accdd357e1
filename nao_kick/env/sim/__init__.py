"""MuJoCo simulation of the NAO: timing presets, the servo model and the stepping loop."""
