"""Hardware in the loop (docs/algorithms.md section 8, paper section 3.1): the algorithm on a board, the robot
in the simulator, linked by the line protocol of docs/hil-protocol.md.

Modules: `protocol` (framing, parser, errors), `host` (the host loop, the in-process
reference and the spawn / TCP / serial transports), `board_main` (the board side, shipped
as main.py), `firmware` (the bundle for a board), `robot_template` (robot.py, no host).
"""
