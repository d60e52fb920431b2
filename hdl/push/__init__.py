"""Paper 002's push-recovery controller core (:mod:`.controller`)."""

from .controller import (CMD_LAYOUT, OBS_LAYOUT, OBS_LAYOUT_LATERAL, PushController,
                         default_core, settings_words)

__all__ = ["PushController", "OBS_LAYOUT", "OBS_LAYOUT_LATERAL", "CMD_LAYOUT", "settings_words",
           "default_core"]
