"""The one error type the CLI turns into a single clear line and a non-zero exit."""


class UserError(Exception):
    """Bad input from the user (file, scene, camera, recording). Message is shown as is."""
