from platformio.public import PlatformBase


class MiuranativePlatform(PlatformBase):
    pass
