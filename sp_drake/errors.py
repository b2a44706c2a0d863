"""The project's exception types: bad input raises one of these, never a bare traceback."""


class SPError(Exception):
    """Base class for every error the project raises on bad input."""


class CategoryError(SPError, ValueError):
    """An object or receptacle name that the vocabulary does not know."""


class SceneError(SPError):
    """A malformed, inconsistent or physically impossible scene description."""


class ConfigError(SPError):
    """A configuration file or value that cannot be used."""


class ImageError(SPError):
    """An image, depth map or mask with the wrong shape, dtype or values."""


class DatasetError(SPError):
    """A dataset root, manifest or sample that is missing, corrupt or inconsistent."""


class CheckpointError(SPError):
    """A model or weights file that is missing, unreadable or of the wrong kind."""
