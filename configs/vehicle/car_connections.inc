  "driver.OUT -> car.STEER", "car.YAW_RATE -> gyro.IN", "car.AY -> accel.IN"
