"""What the NAO senses: encoders, IMU, torso angles and FSRs, with the noise levels of one table."""
