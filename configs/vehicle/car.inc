# The test car and its sensors, shared by the laps and the oversteer run. Gyro and accelerometer
# noise as a vehicle's inertial sensors show it at 25 Hz (vibration included).
  { name = "car";   type = "plant.vehicle_lateral"; v = 20.0; mu_f = 1.0; mu_r = 1.0; },
  { name = "gyro";  type = "fault.noise"; sigma = 0.2; },     # yaw rate, deg/s
  { name = "accel"; type = "fault.noise"; sigma = 0.1; }      # lateral acceleration, m/s2
