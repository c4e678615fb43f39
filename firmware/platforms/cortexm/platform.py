from platformio.public import PlatformBase


class MiuracortexmPlatform(PlatformBase):
    pass
