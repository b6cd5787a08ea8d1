"""Move an arm with ur_rtde: unchanged against a real UR or `framekin sim ur5e --host 127.0.0.2`."""

import sys

import dashboard_client
import rtde_control
import rtde_receive

host = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.2"
home = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]

control = rtde_control.RTDEControlInterface(host)
receive = rtde_receive.RTDEReceiveInterface(host)
dashboard = dashboard_client.DashboardClient(host)
dashboard.connect()
print(dashboard.robotmode(), "|", dashboard.safetystatus())

control.moveJ(home, 1.05, 1.4)  # a synchronised trapezoidal joint move
pose = receive.getActualTCPPose()
pose[2] -= 0.10  # 10 cm down, on a straight line
control.moveL(pose, 0.25, 1.2)
print("TCP:", [round(x, 4) for x in receive.getActualTCPPose()])

control.stopScript()
for client in (control, receive, dashboard):
    client.disconnect()
