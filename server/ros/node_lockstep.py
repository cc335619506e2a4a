"""The node's side of lockstep (`qbo sim-node --lockstep`): a request in, a reply out.

Lockstep (`--lockstep`, as CARLA's synchronous mode): the world stands until the
controller asks, on /qbo_sim/lockstep/request, for one control tick (1/20 s), a sonar
reading, an image or the odometry's reset, each with the commands that hold from then on;
the node does it, publishes what it sensed on the robot's topics and replies on
/qbo_sim/lockstep/reply with the readings as exact numbers.  The body ticks at the
control period and draws its noise at the same calls as `--robot sim`'s, so a run over
ROS makes the same decisions as one in the server's own process.

The controller's side is server/ros/lockstep.py.  The node (server/ros/sim_node.py) reads
each request from /qbo_sim/lockstep/request in its physics loop, hands it here, and
publishes the reply on /qbo_sim/lockstep/reply; between requests its world stands.
"""

from __future__ import annotations

import json
from typing import Protocol

from server.ros.node_topics import NodeTopics
from sim.qbo import SimQbo
from sim.world import World


class LockstepNode(Protocol):
    """What of the node (server/ros/sim_node.py's SimQboNode) a request uses."""

    robot: SimQbo
    world: World
    topics: NodeTopics

    def stamp(self):
        """The ROS time now, as a message's stamp."""

    def tick_published(self, tick: int) -> None:
        """After a tick: its clock, its sensors but the sonars, its contacts."""


class LockstepReplies:
    """Serves one world's requests; a new world (reset_world) gets a new one."""

    def __init__(self, node: LockstepNode):
        self._node = node
        self._replied = (0, 0)  # collisions, contacts already in a reply
        self._ticks = 0

    def serve(self, text: str) -> dict:
        """One request: {"seq", "do": tick|sonar|image|reset_odometry|sense, "velocity":
        [m/s, rad/s], "head": [pan deg, tilt deg] or null, "begin_action": bool}; the
        reply: {"seq", "time_s", "odometry": [x m, y m, heading deg], "head": [pan, tilt
        deg], "truth": [x m, y m, yaw deg], "path_length_m", "collisions", "contacts"
        (those begun since the last reply, robot time), "sonar" or "images" (the count
        published so far) for those requests}, or {"seq", "error"} for a bad one."""
        try:
            request = json.loads(text)
            seq, do = request["seq"], request["do"]
            velocity, head = request["velocity"], request.get("head")
        except (ValueError, KeyError, TypeError) as exc:
            return {"seq": None, "error": f"not a lockstep request ({exc}): {text[:200]}"}
        if do not in ("tick", "sonar", "image", "reset_odometry", "sense"):
            return {"seq": seq, "error": f"no such lockstep request: {do!r}"}
        node = self._node
        robot = node.robot
        robot.set_base_velocity(*velocity)
        if head is not None:
            robot.set_head(*head)
        if request.get("begin_action"):
            robot.begin_action()
        reply: dict = {"seq": seq}
        if do == "tick":
            robot.tick()
            self._ticks += 1
            node.tick_published(self._ticks)
        elif do == "sonar":
            reply["sonar"] = list(robot.sonar_ranges())
            node.topics.sonar_readings(reply["sonar"], node.stamp())
        elif do == "image":
            node.topics.image(robot.camera_image(), node.stamp())
            reply["images"] = node.topics.images_sent
        elif do == "reset_odometry":
            robot.reset_odometry()
        odo = robot.odometry()
        collisions, contacts = self._replied
        self._replied = (len(robot.collisions), len(robot.contacts))
        reply.update(
            time_s=robot.time_s(), odometry=[odo.x_m, odo.y_m, odo.heading_deg],
            head=list(robot.head_position()), truth=list(robot.true_pose()),
            path_length_m=robot.path_length_m,
            collisions=[[t, node.world.body_name(body)]
                        for t, body in robot.collisions[collisions:]],
            contacts=[[t, part, node.world.body_name(body)]
                      for t, part, body in robot.contacts[contacts:]])
        return reply

