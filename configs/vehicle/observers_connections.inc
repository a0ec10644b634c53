  "accel.OUT -> ay_obs.Y", "driver.OUT -> ay_obs.U", "gyro.OUT -> yaw_obs.Y", "driver.OUT -> yaw_obs.U",
  "yaw_obs.FLAG -> oversteer.FLAG[0]", "ay_obs.FLAG -> oversteer.FLAG[1]", "oversteer.DIAG -> board.IN"
