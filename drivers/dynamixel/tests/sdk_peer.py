"""Drive the Rust Dynamixel simulator with the official ROBOTIS SDK (dynamixel-sdk 4.1.0).

Usage: sdk_peer.py <slave_path>. Prints one line per check; exits non-zero on the
first failure. The SDK's reply timeout (about 35 ms) is too tight for a loaded CI
machine, so LATENCY_TIMER is raised before any port is opened.
"""
import sys
import time

import dynamixel_sdk.port_handler as port_handler

port_handler.LATENCY_TIMER = 200

from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler, PortHandler  # noqa: E402

IDS = (1, 2)
MODELS = {1: 1020, 2: 1060}
ADDR_TORQUE, ADDR_PROFILE_ACCEL, ADDR_PROFILE_VELOCITY = 64, 108, 112
ADDR_GOAL, ADDR_MOVING, ADDR_PRESENT = 116, 122, 132
MAX_POSITION_LIMIT = 3072
DATA_LIMIT_ERROR = 6


def fail(message):
    print(f"FAIL {message}")
    sys.exit(1)


def ok(message):
    print(f"ok   {message}")


def comm(packet, what, result, error=0):
    if result != COMM_SUCCESS:
        fail(f"{what}: {packet.getTxRxResult(result)}")
    if error != 0:
        fail(f"{what}: {packet.getRxPacketError(error)}")


def le32(value):
    return [value & 0xFF, (value >> 8) & 0xFF, (value >> 16) & 0xFF, (value >> 24) & 0xFF]


def main():
    port = PortHandler(sys.argv[1])
    packet = PacketHandler(2.0)
    if not port.openPort() or not port.setBaudRate(57600):
        fail(f"open {sys.argv[1]} at 57600")
    ok(f"opened {sys.argv[1]}")

    for dxl_id in IDS:
        model, result, error = packet.ping(port, dxl_id)
        comm(packet, f"ping {dxl_id}", result, error)
        if model != MODELS[dxl_id]:
            fail(f"ping {dxl_id}: model {model}, expected {MODELS[dxl_id]}")
        ok(f"ping {dxl_id}: model {model}")

    start, result, error = packet.read4ByteTxRx(port, 1, ADDR_PRESENT)
    comm(packet, "read present position", result, error)
    if not 0 <= start < 4096:
        fail(f"present position {start} outside one turn")
    ok(f"present position of 1: {start}")

    for dxl_id in IDS:
        # Slow enough that Moving is seen set, fast enough to finish in a second.
        comm(packet, f"profile acceleration {dxl_id}", *packet.write4ByteTxRx(port, dxl_id, ADDR_PROFILE_ACCEL, 100))
        comm(packet, f"profile velocity {dxl_id}", *packet.write4ByteTxRx(port, dxl_id, ADDR_PROFILE_VELOCITY, 200))
        comm(packet, f"torque on {dxl_id}", *packet.write1ByteTxRx(port, dxl_id, ADDR_TORQUE, 1))
    ok("torque on for both")

    comm(packet, "write goal 2300 to 1", *packet.write4ByteTxRx(port, 1, ADDR_GOAL, 2300))
    goal, result, error = packet.read4ByteTxRx(port, 1, ADDR_GOAL)
    comm(packet, "read back goal", result, error)
    if goal != 2300:
        fail(f"goal reads back as {goal}")
    ok("write goal 2300 to 1 (read back)")

    goals = {1: 2500, 2: 1600}
    sync_write = GroupSyncWrite(port, packet, ADDR_GOAL, 4)
    for dxl_id, value in goals.items():
        if not sync_write.addParam(dxl_id, le32(value)):
            fail(f"sync write addParam {dxl_id}")
    comm(packet, "sync write goals", sync_write.txPacket())
    ok(f"sync write goals {goals}")

    sync_read = GroupSyncRead(port, packet, ADDR_PRESENT, 4)
    for dxl_id in IDS:
        sync_read.addParam(dxl_id)
    comm(packet, "sync read present positions", sync_read.txRxPacket())
    positions = {}
    for dxl_id in IDS:
        if not sync_read.isAvailable(dxl_id, ADDR_PRESENT, 4):
            fail(f"sync read: no data from {dxl_id}")
        positions[dxl_id] = sync_read.getData(dxl_id, ADDR_PRESENT, 4)
    ok(f"sync read present positions {positions}")

    seen_moving = False
    deadline = time.monotonic() + 10.0
    while True:
        moving = 0
        for dxl_id in IDS:
            value, result, error = packet.read1ByteTxRx(port, dxl_id, ADDR_MOVING)
            comm(packet, f"read moving {dxl_id}", result, error)
            moving |= value
        seen_moving |= bool(moving)
        if not moving:
            break
        if time.monotonic() > deadline:
            fail("still moving after 10 s")
    if not seen_moving:
        fail("Moving was never set during the move")
    for dxl_id, value in goals.items():
        present, result, error = packet.read4ByteTxRx(port, dxl_id, ADDR_PRESENT)
        comm(packet, f"read present {dxl_id}", result, error)
        if present != value:
            fail(f"{dxl_id} stopped at {present}, goal {value}")
    ok(f"moving cleared; positions reached {goals}")

    result, error = packet.write4ByteTxRx(port, 1, ADDR_GOAL, MAX_POSITION_LIMIT + 100)
    comm(packet, "write beyond the limit (communication)", result)
    if error & 0x7F != DATA_LIMIT_ERROR:
        fail(f"goal beyond the max position limit: error byte {error:#04x}, expected data limit ({DATA_LIMIT_ERROR})")
    ok(f"goal beyond the limit refused: {packet.getRxPacketError(error)}")

    port.closePort()
    print("all checks passed")


if __name__ == "__main__":
    main()
