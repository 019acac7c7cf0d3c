"""A bench the model did not write: MuJoCo physics behind a StandardFirmata board or a
Dynamixel Protocol 2.0 bus on a pseudo-terminal, with the effects the kinetic model lacks
(docs/mujoco-bench.md).

Run it with ``python -m cpgwalk.mujoco_bench --protocol firmata|dynamixel``; drive it with
``cpgwalk run --device PTY --protocol ...``. Pure Python, numpy and ``mujoco`` (imported only
by :mod:`.plant`, so the codecs and the file readers work without it); it needs nothing of
the compiled extension.
"""
