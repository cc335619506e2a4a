"""What the tests share: bodies, scripted servers and clients, ROS runs, records."""
