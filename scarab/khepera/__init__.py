"""The Khepera II driver: protocol, transport, configuration and the robot link.

Modules (imported on demand, so the run path stays light):

* ``protocol``: commands, replies, the bounded line splitter;
* ``transport``: pyserial's ``serial_for_url`` (serial devices, ``socket://``, ...);
* ``config``: ``RobotConfig`` and the shipped profiles (``khepera``, ``sim``);
* ``options``: ``robot_sources_from_args`` for ``scarab run``;
* ``link``: ``KheperaSource``, the robot as a runtime source.

See docs/khepera.md.
"""
