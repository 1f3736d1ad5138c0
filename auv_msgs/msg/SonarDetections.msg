# All contacts of one sonar scan. header.stamp: scan time; header.frame_id: base_link_frd.
std_msgs/Header header
float64 range_max_m            # sensor range R_sensor [m]
SonarDetection[] detections
