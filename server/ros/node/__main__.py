"""`python -m server.ros.node`: the simulated Q.bo node (server/ros/node/sim_node.py)."""

from server.ros.node.sim_node import main

main()
