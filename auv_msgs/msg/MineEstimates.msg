# All current mine estimates. header.frame_id: map_ned; header.stamp: the step they answer.
std_msgs/Header header
MineEstimate[] mines
