  "accel.OUT -> ay_obs.Y", "driver.OUT -> ay_obs.U", "gyro.OUT -> yaw_obs.Y", "driver.OUT -> yaw_obs.U"
