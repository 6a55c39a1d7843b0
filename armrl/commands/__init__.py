"""What a user starts: the command line, baselines, sweeps, benchmarks, figure workers.

Owns ``armrl`` (:mod:`~armrl.commands.cli`), :mod:`~armrl.commands.compare`,
:mod:`~armrl.commands.sweep`, :mod:`~armrl.commands.bench` and the worker processes that draw a
run's figures while it simulates. The top layer: nothing imports it.
May import: any part of armrl.
Must not import: nothing is forbidden; nothing else in armrl imports this folder.
"""
