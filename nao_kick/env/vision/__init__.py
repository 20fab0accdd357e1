"""The ball seen through the NAO's cameras: render, detect (OpenCV), project to the ground, track."""
