# A kinesthetic-teaching event: marks where a demonstration starts and stops.
# event: "start", "stop" or "discard" (drop the demonstration since the last start).
std_msgs/Header header
string event
string label
