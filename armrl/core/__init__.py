"""The shared vocabulary: the user's errors, the registries of kinds, the random streams.

Owns :class:`~armrl.core.errors.ArmrlError` and its kinds, the registries a scenario's ``kind``
names, the protocols of a run's sides (:mod:`~armrl.core.contracts`: controller, plant,
reference, disturbance, scenario reader), every random draw's stream, and the memory check made
before a run allocates. At the
bottom, so that every layer can raise a user's error and draw from its own stream.
May import: nothing of armrl.
Must not import: any folder.
"""
