"""Procedures that measure the controllers' parameters on the simulated robot: the servo gains of the
black-box interface (``servos``), the kick's rest distance vs strike speed (``kick``) and the open-loop
keyframe kick (``keyframes``). They drive the simulator, envs and controllers — the servo fit itself
(``servos.fit_servo_gains``) needs only a recording and the model; nothing imports them (``nao-kick
identify-servos | calibrate-kick | record-keyframes``)."""
