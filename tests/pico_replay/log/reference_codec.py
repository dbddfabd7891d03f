"""A slow, obvious reference for pico_replay.log.codec: rosbags message objects all the way."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pico_replay.log import schema
from pico_replay.log.codec import EncodedMessage, stamp_from_ns
from pico_replay.run.records import TickRecord

_DEBUG_FIELDS = (
    "segments_in_robot",
    "corners_in_robot",
    "corner_convex",
    "gaps_in_robot",
    "setpoint_in_robot",
    "particles_in_map",
)
_EMPTY_F32 = np.zeros(0, np.float32)
_ZERO_COV = np.zeros(36, np.float64)


def _types() -> Any:
    t = schema.typestore().types
    names = {
        "header": "std_msgs/msg/Header",
        "tick": "pico_msgs/msg/Tick",
        "laser": "sensor_msgs/msg/LaserScan",
        "odometry": "nav_msgs/msg/Odometry",
        "pose_wc": "geometry_msgs/msg/PoseWithCovariance",
        "pose_wc_stamped": "geometry_msgs/msg/PoseWithCovarianceStamped",
        "pose": "geometry_msgs/msg/Pose",
        "pose_stamped": "geometry_msgs/msg/PoseStamped",
        "point": "geometry_msgs/msg/Point",
        "quaternion": "geometry_msgs/msg/Quaternion",
        "twist": "geometry_msgs/msg/Twist",
        "twist_wc": "geometry_msgs/msg/TwistWithCovariance",
        "vector3": "geometry_msgs/msg/Vector3",
        "string": "std_msgs/msg/String",
        "empty": "std_msgs/msg/Empty",
        "fsm": "pico_msgs/msg/FsmState",
        "links": "pico_msgs/msg/LinkCosts",
        "debug": "pico_msgs/msg/DebugGeometry",
        "event": "pico_msgs/msg/SimEvent",
        "timing": "pico_msgs/msg/StackTiming",
    }
    return SimpleNamespace(**{k: t[v] for k, v in names.items()})


def _ser(msg: Any, msgtype: str) -> bytes:
    return bytes(schema.typestore().serialize_cdr(msg, msgtype))


def _planar_pose(x: float, y: float, yaw: float) -> Any:
    ty = _types()
    return ty.pose(
        position=ty.point(x=x, y=y, z=0.0),
        orientation=ty.quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw)),
    )


def reference_encode(record: TickRecord) -> list[EncodedMessage]:
    """The message group of ``record``, built as rosbags message objects and serialized by the
    typestore: the obvious way, which the packed encoder of codec.py must match byte for byte."""
    ty = _types()
    tick, command, trace = record.tick, record.command, record.trace
    t_ns = tick.t_ns
    stamp = stamp_from_ns(t_ns)
    laser, odom, pose, gt = tick.laser, tick.odom, trace.pose, record.ground_truth
    out: list[EncodedMessage] = []

    tick_msg = ty.tick(
        index=tick.index,
        stamp=stamp,
        has_laser=laser is not None,
        laser_stamp=stamp_from_ns(laser.t_ns if laser is not None else 0),
        laser_angle_min=laser.angle_min if laser is not None else 0.0,
        laser_angle_increment=laser.angle_increment if laser is not None else 0.0,
        laser_range_min=laser.range_min if laser is not None else 0.0,
        laser_range_max=laser.range_max if laser is not None else 0.0,
        has_odom=odom is not None,
        odom_stamp=stamp_from_ns(odom.t_ns if odom is not None else 0),
        odom_x=odom.x if odom is not None else 0.0,
        odom_y=odom.y if odom is not None else 0.0,
        odom_yaw=odom.a if odom is not None else 0.0,
        pose_yaw=pose.a if pose is not None else 0.0,
        ground_truth_yaw=gt.a if gt is not None else 0.0,
    )
    out.append(EncodedMessage(schema.TICK, _ser(tick_msg, "pico_msgs/msg/Tick"), t_ns))

    if laser is not None:
        n = laser.ranges.size
        scan = ty.laser(
            header=ty.header(stamp=stamp_from_ns(laser.t_ns), frame_id=schema.LASER_FRAME),
            angle_min=laser.angle_min,
            angle_max=laser.angle_min + max(n - 1, 0) * laser.angle_increment,
            angle_increment=laser.angle_increment,
            time_increment=0.0,
            scan_time=0.0,
            range_min=laser.range_min,
            range_max=laser.range_max,
            ranges=laser.ranges,
            intensities=_EMPTY_F32,
        )
        data = _ser(scan, "sensor_msgs/msg/LaserScan")
        out.append(EncodedMessage(schema.LASER, data, laser.t_ns))

    if odom is not None:
        odom_msg = ty.odometry(
            header=ty.header(stamp=stamp_from_ns(odom.t_ns), frame_id=schema.ODOM_FRAME),
            child_frame_id="",
            pose=ty.pose_wc(pose=_planar_pose(odom.x, odom.y, odom.a), covariance=_ZERO_COV),
            twist=ty.twist_wc(
                twist=ty.twist(
                    linear=ty.vector3(x=0.0, y=0.0, z=0.0),
                    angular=ty.vector3(x=0.0, y=0.0, z=0.0),
                ),
                covariance=_ZERO_COV,
            ),
        )
        data = _ser(odom_msg, "nav_msgs/msg/Odometry")
        out.append(EncodedMessage(schema.ODOM, data, odom.t_ns))

    twist = ty.twist(
        linear=ty.vector3(x=command.vx, y=command.vy, z=0.0),
        angular=ty.vector3(x=0.0, y=0.0, z=command.va),
    )
    out.append(EncodedMessage(schema.CMD_VEL, _ser(twist, "geometry_msgs/msg/Twist"), t_ns))
    if command.speak is not None:
        data = _ser(ty.string(data=command.speak), "std_msgs/msg/String")
        out.append(EncodedMessage(schema.SPEAK, data, t_ns))
    if command.open_door:
        data = _ser(ty.empty(), "std_msgs/msg/Empty")
        out.append(EncodedMessage(schema.OPEN_DOOR, data, t_ns))

    if pose is not None:
        cov = np.zeros(36, np.float64)
        cov[0] = cov[7] = pose.sigma_xy_m * pose.sigma_xy_m
        cov[35] = pose.sigma_a_rad * pose.sigma_a_rad
        pose_msg = ty.pose_wc_stamped(
            header=ty.header(stamp=stamp, frame_id=pose.frame),
            pose=ty.pose_wc(pose=_planar_pose(pose.x, pose.y, pose.a), covariance=cov),
        )
        data = _ser(pose_msg, "geometry_msgs/msg/PoseWithCovarianceStamped")
        out.append(EncodedMessage(schema.POSE, data, t_ns))
    if trace.fsm is not None:
        fsm = trace.fsm
        fsm_msg = ty.fsm(
            stamp=stamp,
            machine=fsm.machine,
            state=fsm.state,
            has_event=fsm.event is not None,
            event=fsm.event or "",
        )
        out.append(EncodedMessage(schema.FSM, _ser(fsm_msg, "pico_msgs/msg/FsmState"), t_ns))
    if trace.links is not None:
        links = trace.links
        links_msg = ty.links(
            stamp=stamp,
            edge_from=np.ascontiguousarray(links.edges[:, 0]),
            edge_to=np.ascontiguousarray(links.edges[:, 1]),
            costs=links.costs,
            path=np.asarray(links.path, dtype=np.int32),
        )
        data = _ser(links_msg, "pico_msgs/msg/LinkCosts")
        out.append(EncodedMessage(schema.LINKS, data, t_ns))
    if trace.debug is not None:
        arrays: dict[str, NDArray[np.float64]] = {}
        for name in _DEBUG_FIELDS:
            array: NDArray[np.float64] = getattr(trace.debug, name)
            arrays[name] = array.reshape(-1)
        data = _ser(ty.debug(stamp=stamp, **arrays), "pico_msgs/msg/DebugGeometry")
        out.append(EncodedMessage(schema.DEBUG, data, t_ns))

    if gt is not None:
        gt_msg = ty.pose_stamped(
            header=ty.header(stamp=stamp, frame_id="map"), pose=_planar_pose(gt.x, gt.y, gt.a)
        )
        data = _ser(gt_msg, "geometry_msgs/msg/PoseStamped")
        out.append(EncodedMessage(schema.GROUND_TRUTH, data, t_ns))
    for event in record.events:
        event_msg = ty.event(
            stamp=stamp_from_ns(event.t_ns), kind=event.kind.value, detail=event.detail
        )
        data = _ser(event_msg, "pico_msgs/msg/SimEvent")
        out.append(EncodedMessage(schema.EVENTS, data, event.t_ns))
    if record.timing is not None:
        timing = record.timing
        timing_msg = ty.timing(
            stamp=stamp,
            total_ns=timing.total_ns,
            components=list(timing.names),
            component_ns=np.array(timing.component_ns, dtype=np.int64),
            cost_ns=timing.cost_ns,
        )
        data = _ser(timing_msg, "pico_msgs/msg/StackTiming")
        out.append(EncodedMessage(schema.TIMING, data, t_ns))
    return out
