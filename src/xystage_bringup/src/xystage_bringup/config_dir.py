"""A lab's own configuration directory: a copy of the shipped YAML files that stage.launch reads (its
`config_dir` argument), made from the installed or the devel package alike.

The shipped folder may be reached through a link (the devel space's `config` points at the repository's
top-level `config/`); the copy is always of the files themselves, never of a link."""
import os
import shutil
from typing import List, Optional

# What stage.launch (through driver.launch, controller.launch, model.launch) loads from config_dir.
STACK_FILES = ("plant.yaml", "stage.yaml", "driver.yaml", "simulator.yaml", "controller.yaml",
               "stage_geometry.yaml", "model.yaml")


class ConfigDirError(Exception):
    """A configuration directory that cannot be made or used; the message names the path and the reason."""


def shipped_config_dir() -> str:
    """The package's own config/ folder, links resolved."""
    import rospkg
    return os.path.realpath(os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config"))


def init_config_dir(target: str, source: Optional[str] = None) -> List[str]:
    """Copies STACK_FILES from source (default: the shipped folder) into target, which must not exist or be
    empty. Returns the paths written. Raises ConfigDirError before writing anything when it cannot finish."""
    source = source or shipped_config_dir()
    missing = [name for name in STACK_FILES if not os.path.isfile(os.path.join(source, name))]
    if missing:
        raise ConfigDirError(f"{source}: the shipped configuration lacks {', '.join(missing)}")
    if os.path.lexists(target):
        if not os.path.isdir(target):
            raise ConfigDirError(f"{target} exists and is not a directory")
        if os.listdir(target):
            raise ConfigDirError(f"{target} exists and is not empty: refusing to overwrite a configuration; "
                                 f"pick a new directory or remove this one")
    os.makedirs(target, exist_ok=True)
    written = []
    for name in STACK_FILES:
        destination = os.path.join(target, name)
        shutil.copyfile(os.path.join(source, name), destination)   # follows links: a real file
        written.append(destination)
    return written


def check_config_dir(directory: str) -> List[str]:
    """The problems that would stop stage.launch from loading directory (empty list: none): a missing
    folder, a missing, linked-away or unreadable file, or YAML that does not parse to a mapping."""
    import yaml
    if not os.path.isdir(directory):
        return [f"{directory}: no such directory"]
    problems = []
    for name in STACK_FILES:
        path = os.path.join(directory, name)
        if not os.path.isfile(path):
            problems.append(f"{path}: missing ({'a dangling link' if os.path.lexists(path) else 'no such file'})")
            continue
        try:
            with open(path) as f:
                content = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as error:
            problems.append(f"{path}: unreadable: {error}")
            continue
        if not isinstance(content, dict):
            problems.append(f"{path}: not a YAML mapping of parameters")
    return problems
