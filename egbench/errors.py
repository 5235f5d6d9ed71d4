"""Errors that the CLI prints as one line (exit 2 for configuration, 1 for runtime)."""


class EgbenchError(Exception):
    """Base of every error egbench reports to a user without a traceback."""

    exit_code = 1


class ConfigError(EgbenchError):
    """Bad input: a suite, a gripper folder, plugin options."""

    exit_code = 2


class UnknownPluginError(ConfigError):
    pass


class PluginLoadError(EgbenchError):
    """A plugin's entry point failed to import or is not what its group expects."""


class SimulatorUnavailableError(EgbenchError):
    """A backend cannot run on this machine (no render device, missing system library)."""


class UnsupportedGripperError(EgbenchError):
    """A contact generator cannot represent this gripper (UniGrasp: a closed-loop hand). A trial records it as the
    closed failure reason ``unsupported_gripper``, not as an error."""


class StoreError(EgbenchError):
    pass
