"""The server: the `qbo` command line over the protocol (wire/), the atomic actions
(actions/), the baselines and evaluations, the ways out (foxglove/, ros/) and the bench.
Importing it registers the body over ROS with sim/bodies.py's factory."""

from sim.bodies import register

register("ros", "server.ros.client.missions:ros_body")
