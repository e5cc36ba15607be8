#!/usr/bin/env python3
"""A visroad client in Python, on iceoryx2's Python bindings (pip install
iceoryx2==0.10.0): sends a joint goal, or a goal image pair, to the running
daemon and prints every response until the last one, one JSON object a line.

    visroad_goal.py --prefix visroad_ --joints 10 -5 20
    visroad_goal.py --prefix visroad_ --images cam0.png cam1.png

Run it as the daemon's user. The message layouts and service settings are
those of docs/ipc.md; iceoryx2 refuses to connect when they differ.
"""

import argparse
import ctypes
import json
import struct
import sys
import time
import zlib

import iceoryx2 as iox2

MAX_JOINTS = 6
PROTOCOL_VERSION = 1
GOAL_IMAGES, GOAL_JOINTS = 1, 2
GRAY8, RGB8 = 1, 2
EVENTS = {1: "Accepted", 2: "Rejected", 3: "Progress", 4: "Done", 5: "Aborted"}
REJECT = {1: "BadRequest", 2: "Uncertain", 3: "OutOfLimits", 4: "NoPath", 5: "Busy",
          6: "Unavailable", 7: "DriverFault", 8: "ViewDisturbed", 9: "Ambiguous", 10: "Unseen",
          11: "Blocked"}
ABORT = {1: "Halted", 2: "Diverged", 3: "CameraLost", 4: "DriverFault", 5: "Preempted",
         6: "ViewDisturbed", 7: "Blocked"}


class ImageDesc(ctypes.Structure):
    _fields_ = [("width", ctypes.c_uint32), ("height", ctypes.c_uint32),
                ("pixel_format", ctypes.c_uint32), ("byte_len", ctypes.c_uint32)]

    @staticmethod
    def type_name() -> str:
        return "visroad.ImageDesc.v1"


class GoalRequestHeader(ctypes.Structure):
    _fields_ = [("protocol_version", ctypes.c_uint32), ("kind", ctypes.c_uint32),
                ("request_id", ctypes.c_uint64), ("n_joints", ctypes.c_uint32),
                ("_reserved", ctypes.c_uint32), ("goal_deg", ctypes.c_double * MAX_JOINTS),
                ("images", ImageDesc * 2)]

    @staticmethod
    def type_name() -> str:
        return "visroad.GoalRequestHeader.v1"


class ReasonText(ctypes.Structure):
    _fields_ = [("len", ctypes.c_uint32), ("bytes", ctypes.c_uint8 * 188)]

    def text(self) -> str:
        n = min(self.len, len(self.bytes))
        return bytes(self.bytes[:n]).decode("utf-8", errors="replace")


class GoalResponse(ctypes.Structure):
    _fields_ = [("request_id", ctypes.c_uint64), ("event", ctypes.c_uint32),
                ("reason", ctypes.c_uint32), ("plan_id", ctypes.c_uint64),
                ("n_joints", ctypes.c_uint32), ("waypoints_total", ctypes.c_uint32),
                ("waypoints_reached", ctypes.c_uint32), ("_reserved", ctypes.c_uint32),
                ("goal_deg", ctypes.c_double * MAX_JOINTS),
                ("goal_sigma_deg", ctypes.c_double * MAX_JOINTS),
                ("position_deg", ctypes.c_double * MAX_JOINTS), ("detail", ReasonText)]

    @staticmethod
    def type_name() -> str:
        return "visroad.GoalResponse.v2"


def read_png(path: str):
    """(width, height, pixel code, bytes) of an 8-bit gray or RGB PNG, in
    plain Python: the daemon takes raw Gray8 or Rgb8 pixels."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, width = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or colour not in (0, 2) or interlace:
                raise ValueError(f"{path}: only 8-bit gray or RGB, non-interlaced PNGs")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    channels = 1 if colour == 0 else 3
    raw, stride = zlib.decompress(idat), width * channels
    out, prev = bytearray(), bytearray(stride)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += line
        prev = line
    return width, height, GRAY8 if channels == 1 else RGB8, bytes(out)


def goal_service(node):
    """The goal service with the daemon's settings (visroad_ipc::Services::open)."""
    return (node.service_builder(iox2.ServiceName.new("visroad/v1/goal"))
            .request_response(iox2.Slice[ctypes.c_uint8], GoalResponse)
            .request_header(GoalRequestHeader)
            .enable_fire_and_forget_requests(False)
            .max_clients(8).max_servers(1)
            .max_active_requests_per_client(2)
            .max_response_buffer_size(64)
            .open_or_create())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--prefix", default="visroad_", help="the daemon's daemon.ipc_prefix")
    goal = ap.add_mutually_exclusive_group(required=True)
    goal.add_argument("--joints", nargs="+", type=float, metavar="DEG",
                      help="learned joints of the goal, degrees")
    goal.add_argument("--images", nargs=2, metavar="PNG", help="the goal's cam0 and cam1 views")
    ap.add_argument("--timeout-s", type=float, default=120.0)
    args = ap.parse_args()

    header = GoalRequestHeader(protocol_version=PROTOCOL_VERSION, request_id=int(time.time_ns()))
    payload = b""
    if args.joints:
        if len(args.joints) > MAX_JOINTS:
            ap.error(f"--joints: at most {MAX_JOINTS} angles")
        header.kind, header.n_joints = GOAL_JOINTS, len(args.joints)
        for i, v in enumerate(args.joints):
            header.goal_deg[i] = v
    else:
        header.kind = GOAL_IMAGES
        for c, path in enumerate(args.images):
            w, h, code, px = read_png(path)
            header.images[c] = ImageDesc(w, h, code, len(px))
            payload += px

    # iceoryx2 warns that it runs on its built-in defaults; errors still show.
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    config = iox2.config.global_config()
    config.global_cfg.prefix = iox2.FileName.new(args.prefix)
    node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
    client = goal_service(node).client_builder().initial_max_slice_len(max(len(payload), 1)).create()
    request = client.loan_slice_uninit(len(payload))
    ctypes.memmove(request.user_header(), ctypes.byref(header), ctypes.sizeof(header))
    if payload:
        ctypes.memmove(request.payload().as_ptr(), payload, len(payload))
    pending = request.assume_init().send()
    if pending.number_of_server_connections == 0:
        print(f"no visroad daemon serves IPC domain `{args.prefix}`", file=sys.stderr)
        return 1

    deadline = time.monotonic() + args.timeout_s
    while time.monotonic() < deadline:
        response = pending.receive()
        if response is None:
            time.sleep(0.02)
            continue
        r = response.payload().contents
        event = EVENTS.get(r.event, f"unknown {r.event}")
        names = REJECT if event == "Rejected" else ABORT if event == "Aborted" else {}
        n = min(r.n_joints, MAX_JOINTS)
        print(json.dumps({
            "event": event,
            "reason": names.get(r.reason, "") if names else "",
            "waypoints": [r.waypoints_reached, r.waypoints_total],
            "goal_deg": list(r.goal_deg[:n]),
            "position_deg": list(r.position_deg[:n]),
            "detail": r.detail.text(),
        }), flush=True)
        if event in ("Done", "Rejected", "Aborted"):
            return 0 if event == "Done" else 3
    print(f"no final answer within {args.timeout_s} s", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
