# Drive command for a vehicle with Ackermann (car-like) steering.
#
# All values are for the virtual wheel at the centre of the front axle
# ("bicycle model"); the controller turns them into per-wheel commands.
# A velocity, acceleration or jerk of zero means "reach the setpoint as
# fast as you can"; a positive value is a limit on how fast to get there.

# Desired steering angle of the virtual front wheel [rad], left positive.
float32 steering_angle
# Maximum rate at which to change the steering angle [rad/s]; 0 = no limit.
float32 steering_angle_velocity

# Desired forward speed [m/s]; negative drives backwards.
float32 speed
# Maximum acceleration magnitude used to reach the speed [m/s^2]; 0 = no limit.
float32 acceleration
# Maximum jerk magnitude used while accelerating [m/s^3]; 0 = no limit.
float32 jerk
