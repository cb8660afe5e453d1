# Kalibr imu.yaml for the DAVIS346 built-in IMU (MPU-6150 class; made-up but plausible values).
#Accelerometers
accelerometer_noise_density: 1.92e-03   #Noise density (continuous-time) [m/s^2/sqrt(Hz)]
accelerometer_random_walk:   2.71e-04   #Bias random walk [m/s^3/sqrt(Hz)]

#Gyroscopes
gyroscope_noise_density:     1.73e-04   #Noise density (continuous-time) [rad/s/sqrt(Hz)]
gyroscope_random_walk:       1.84e-05   #Bias random walk [rad/s^2/sqrt(Hz)]

rostopic:                    /davis/left/imu      #the IMU ROS topic
update_rate:                 1000.0     #Hz (for discretization of the values above)
