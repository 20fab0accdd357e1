"""Procedures that measure the controllers' parameters on the simulated robot: the servo gains of the
black-box interface (``servos``), the kick's rest distance vs strike speed (``kick``) and the open-loop
keyframe kick (``keyframes``). They drive envs and controllers; nothing imports them (``nao-kick
identify-servos | calibrate-kick | record-keyframes``)."""
