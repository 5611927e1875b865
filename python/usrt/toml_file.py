"""Reading the TOML files usrt takes (parameters, actuation module)."""

from usrt.errors import InputError

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib


def load_toml(path, what, error=InputError):
    """The file's tables as dicts.

    :raises error: (an InputError) naming the file when it cannot be read or parsed.
    """
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise error(f"{path}: cannot read {what} ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: {e}") from None
