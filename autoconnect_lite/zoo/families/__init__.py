"""One builder per morphology family: ``build(rng, dense=None, proportions=BASE) -> RigBuilder``.

Explained in lesson 00.
"""

from . import biped, bird, dragon, fish, octopus, quadruped, snake, spider

#: Family name -> builder, in the fixed order of ``autoconnect_lite.zoo.FAMILIES``.
FAMILY_BUILDERS = {
    "biped": biped.build,
    "quadruped": quadruped.build,
    "bird": bird.build,
    "fish": fish.build,
    "snake": snake.build,
    "spider": spider.build,
    "octopus": octopus.build,
    "dragon": dragon.build,
}
