# An AckermannDrive command together with the time it was issued and the
# frame it refers to.

# Stamp = time of the command; frame_id = the vehicle frame it is meant for.
std_msgs/Header header
# The drive command itself.
AckermannDrive drive
