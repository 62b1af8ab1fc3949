"""The generated pages of the documentation site, and the build hooks that make them.

Pages generated from the code at every build, so that they cannot drift:

* ``environment.md``: the env's manual, the class docstring of
  :class:`prox_env.envs.env.ProxOpsEnv` (its tables are themselves generated from the code),
  after a table of the registered ids read from Gymnasium's registry;
* ``cli.md``: every ``prox-env`` subcommand and flag, walked from
  :func:`prox_env.cli.build_parser`;
* ``api/*.md``: the API reference, a ``::: module`` directive for every public module
  (a new module lands on its package's page by itself);
* inside hand-written pages, each ``<!-- gen:NAME -->`` marker (:data:`SECTIONS`): the
  shipped agents, the packaged configuration files, the paper-case leaderboard
  (every policy flown at build time) and the flat array layouts (docs/model.md §11).

None is kept in ``docs/``: mkdocs loads this file as a hook (``hooks:`` in mkdocs.yml)
and adds the pages to the site in memory. To look at them as files::

    python tools/gen_docs.py              # writes them to build/docs-generated/

The same file is the site's griffe extension (``RuntimeDocstrings``, mkdocstrings'
``extensions:``): for the API reference it renders the reST-style roles of the
docstrings (``:class:`~prox_env.envs.env.ProxOpsEnv```) as cross-references, links
"docs/model.md §N" to that section of the model page, reads the ``#:`` comments above
constants and dataclass fields as their docstrings, and takes a docstring that the code
completes at import (the env manual's tables) from the imported object.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import os
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
#: Where the API reference reads the sources from: the installed layout (prox_env/ with
#: baselines/, agents/, cli/ inside it), made of links to the repository's folders.
API_SOURCE_TREE = REPO / "build" / "api-src"
#: The repository folders installed under prox_env (pyproject.toml's package-dir).
SUBPACKAGES = ("baselines", "agents", "cli", "configs")
#: argparse wraps its usage lines at $COLUMNS: fixed, so the page does not depend on the
#: terminal that built it.
USAGE_COLUMNS = "80"

# --------------------------------------------------------------------------------------
# Text conversions shared by the generated pages and the API reference
# --------------------------------------------------------------------------------------

def _moved_name(dotted: str) -> str:
    """``dotted`` under the env library's folders (docstrings may still name a module by
    its 0.2 flat path, ``prox_env.kernel``, which the import system resolves too)."""
    from prox_env._aliases import new_name
    return new_name(dotted)


ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|exc|obj|const):`(~?)([^`<>]+?)`")
MODEL_SECTION = re.compile(r"docs/model\.md(?: (§\s?(\d+(?:\.\d+)?)))?")


def model_anchors(model_md: Path = DOCS / "model.md") -> dict[str, str]:
    """{section number: heading anchor} of docs/model.md ("3" -> "3-dynamics-truth-model"),
    with the slug function the site uses for heading ids."""
    from markdown.extensions.toc import slugify
    anchors = {}
    if model_md.is_file():
        for line in model_md.read_text(encoding="utf-8").splitlines():
            m = re.match(r"#{2,4}\s+(\d+(?:\.\d+)?)\.?\s", line)
            if m:
                anchors[m.group(1)] = slugify(line.lstrip("#").strip(), "-")
    return anchors


def autoref(identifier: str, text: str, code: bool = True) -> str:
    """An optional cross-reference (mkdocs-autorefs): a link where ``identifier`` is
    documented on the site, plain text where it is not (never a broken link)."""
    body = f"<code>{text}</code>" if code else text
    return f'<autoref identifier="{identifier}" optional>{body}</autoref>'


def convert_text(text: str, resolve=lambda target: target, anchors: dict | None = None) -> str:
    """``text`` with reST roles as cross-references (``resolve(target)`` gives the full
    identifier, or None) and "docs/model.md §N" as links to that section."""
    anchors = model_anchors() if anchors is None else anchors

    def role(m: re.Match) -> str:
        short, target = m.group(1), m.group(2).strip()
        shown = target.rsplit(".", 1)[-1] if short else target
        full = resolve(target)
        return autoref(full, shown) if full else f"`{shown}`"

    def model(m: re.Match) -> str:
        anchor = anchors.get(m.group(2)) if m.group(2) else None
        return autoref(anchor, m.group(0), code=False) if anchor else m.group(0)

    out = []
    in_fence = False
    for line in rst_tables(text).split("\n"):  # never inside a fenced code block
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
        if not in_fence:
            line = MODEL_SECTION.sub(model, ROLE.sub(role, line))
            if line.endswith("::") and not line.endswith(":::"):  # reST literal block marker
                line = line[:-1] if line.strip() != "::" else ""
        out.append(line)
    return "\n".join(out)


RST_BORDER = re.compile(r"^\s*=+(?:\s+=+)+\s*$")


def _rst_row(line: str, starts: list[int]) -> list[str]:
    parts = re.split(r"\s{2,}", line.strip())  # a cell that overflows its column
    if len(parts) == len(starts) and line[:starts[0] + 1].strip():
        return parts
    bounds = starts[1:] + [None]
    return [line[a:b].strip() for a, b in zip(starts, bounds)]


def rst_tables(text: str) -> str:
    """reST simple tables (``====  ====`` borders, one header row) as markdown tables; a
    row whose first cell is empty continues the row above. Anything else is kept."""
    lines = text.split("\n")
    out, i = [], 0
    while i < len(lines):
        if not RST_BORDER.match(lines[i]):
            out.append(lines[i])
            i += 1
            continue
        borders = [j for j in range(i, len(lines)) if RST_BORDER.match(lines[j])][:3]
        if len(borders) < 3 or any(not lines[j].strip() for j in range(borders[0], borders[2])):
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", lines[i])]
        head = [_rst_row(lines[j], starts) for j in range(borders[0] + 1, borders[1])]
        body: list[list[str]] = []
        for j in range(borders[1] + 1, borders[2]):
            cells = _rst_row(lines[j], starts)
            if body and not cells[0]:
                body[-1] = [f"{a} {b}".strip() for a, b in zip(body[-1], cells)]
            else:
                body.append(cells)
        header = [" ".join(col).strip() for col in zip(*head)] if head else [""] * len(starts)

        def row(cells):
            return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

        if out and out[-1].strip():
            out.append("")
        out += [row(header), "|" + "---|" * len(starts), *map(row, body), ""]
        i = borders[2] + 1
    return "\n".join(out)


# --------------------------------------------------------------------------------------
# environment.md: the env's manual
# --------------------------------------------------------------------------------------

def _code(value) -> str:
    return "`" + json.dumps(value, default=str).replace("|", "\\|") + "`"


def registered_envs_table() -> str:
    """One row per registered prox_env id: its class, keyword arguments and spaces
    (read from Gymnasium's registry and an instance of each)."""
    import gymnasium as gym

    import prox_env  # noqa: F401 (registers the ids)
    rows = ["| id | class | registered kwargs | observation, action |", "|---|---|---|---|"]
    for env_id in sorted((k for k in gym.registry if k.startswith("prox_env/")),
                         key=lambda k: (k.rsplit("-v", 1)[1], k)):
        spec = gym.spec(env_id)
        env = gym.make(env_id)
        try:
            obs, act = env.observation_space.shape, env.action_space.shape
        finally:
            env.close()
        module, cls = spec.entry_point.split(":")
        rows.append(f"| `{env_id}` | {autoref(f'{module}.{cls}', cls)} | "
                    f"{_code(spec.kwargs) if spec.kwargs else '–'} | {obs[0]}, {act[0]} |")
    return "\n".join(rows)


def extra_observation_table() -> str:
    """The entries that observation "v1" appends to the 13 of v0 (prox_env.task.observation)."""
    from prox_env.task.observation import EXTRA_GROUPS, OBS_ACTION_CLIP, OBS_SIZE
    rows = ["| Num | Observation | Clip | Present |", "|---|---|---|---|"]
    present = ("v1", "v1 with a base law (residual ids)")
    for g, (name, meaning) in enumerate(EXTRA_GROUPS):
        first = OBS_SIZE + 6 * g
        rows.append(f"| {first}-{first + 5} | `{name}`: {meaning} | ±{OBS_ACTION_CLIP:g} | "
                    f"{present[min(g, 1)]} |")
    return "\n".join(rows)


def environment_page() -> str:
    """The environment page: the registered ids, then the manual (the class docstring
    of ProxOpsEnv, with the tables the code fills in)."""
    from prox_env.envs.env import ProxOpsEnv
    manual = inspect.cleandoc(ProxOpsEnv.__doc__)
    return "\n".join([
        "# The environment",
        "",
        "<!-- generated by tools/gen_docs.py from prox_env.envs.env.ProxOpsEnv.__doc__ and the "
        "Gymnasium registry; edit those, not this page -->",
        "",
        "This page is the env's manual: the docstring of "
        f"{autoref('prox_env.envs.env.ProxOpsEnv', 'prox_env.envs.env.ProxOpsEnv')} "
        "(`help(prox_env.envs.env.ProxOpsEnv)` shows the same text), whose observation, "
        "reward-weight and argument tables are generated from the code. The physics behind "
        "it is on [the model page](model.md).",
        "",
        "## Registered ids",
        "",
        "Importing `prox_env` registers every id; each has a native vector form "
        "(`gymnasium.make_vec(id, num_envs=N, vectorization_mode=\"vector_entry_point\")`). "
        "The v1 ids low-pass filter the action path and observe its state; the residual ids "
        "add the action to AVFTC's command "
        f"({autoref('prox_env.baselines.residual', 'prox_env.baselines.residual')}). "
        "v0 and v1 are both maintained: v1 is a different action path and observation, "
        "not a fix of v0.",
        "",
        registered_envs_table(),
        "",
        "Entries that observation `\"v1\"` appends to the 13 below (plain values, clipped):",
        "",
        extra_observation_table(),
        "",
        convert_text(manual),
        "",
    ])


# --------------------------------------------------------------------------------------
# cli.md: the command line, from the argument parser
# --------------------------------------------------------------------------------------

def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _argument(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.metavar is not None:
        return str(action.metavar)
    if action.choices is not None:
        return "{" + ",".join(map(str, action.choices)) + "}"
    return action.dest.upper() if action.option_strings else action.dest


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS) or action.default == []:
        return ""
    return f"`{action.default}`"


def _help(action: argparse.Action) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    params = {**vars(action), "prog": "", "default": action.default}
    try:
        text = action.help % params
    except (KeyError, TypeError, ValueError):
        text = action.help
    if action.choices is not None and action.metavar is not None:
        text += f" (one of {', '.join(map(str, action.choices))})"
    return text


def _flags(action: argparse.Action) -> str:
    names = action.option_strings or [action.dest]
    return ", ".join(f"`{n}`" for n in names)


def _subcommands(parser: argparse.ArgumentParser):
    for action in parser._actions:  # argparse keeps its subparsers here
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, sub, helps.get(name, "")


def options_table(parser: argparse.ArgumentParser) -> str:
    """A markdown table of a parser's arguments: flags, argument, default, help."""
    rows = ["| option | argument | default | description |", "|---|---|---|---|"]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            continue
        rows.append(f"| {_flags(action)} | {_cell(_argument(action)) and '`' + _cell(_argument(action)) + '`'} "
                    f"| {_cell(_default(action))} | {_cell(_help(action))} |")
    return "\n".join(rows)


def cli_page() -> str:
    """The command-line page: every subcommand of ``prox-env`` with its usage and every
    flag (prox_env.cli.build_parser)."""
    os.environ["COLUMNS"] = USAGE_COLUMNS
    from prox_env.cli import build_parser
    from prox_env.cli import __doc__ as cli_doc
    parser = build_parser()
    subs = list(_subcommands(parser))
    intro = cli_doc.split("\n\n")[-1]  # the paragraph on failures and exit statuses
    lines = [
        "# Command line",
        "",
        "<!-- generated by tools/gen_docs.py from prox_env.cli.build_parser(); edit the "
        "parser, not this page -->",
        "",
        "`prox-env` is installed with the package (`.venv/bin/prox-env` after `make run`). "
        "This page is generated from its argument parser at every build, so every "
        "subcommand and flag below is the one the command accepts. " + " ".join(intro.split()),
        "",
        "| command | what it does |",
        "|---|---|",
    ]
    lines += [f"| [`prox-env {name}`](#prox-env-{name}) | {_cell(help_)} |"
              for name, _, help_ in subs]
    lines += ["", "## prox-env", "", "```text", parser.format_usage().strip(), "```", "",
              options_table(parser), ""]
    for name, sub, help_ in subs:
        lines += [f"## prox-env {name}", "", _cell(help_).rstrip(".") + ".", "",
                  "```text", sub.format_usage().strip(), "```", "", options_table(sub), ""]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# api/*.md: the API reference, one page per group of public modules
# --------------------------------------------------------------------------------------

#: page -> (title, introduction, modules in the page's order). A public module that no
#: page names goes to its package's page (baselines, agents, cli), or for the env
#: library to "More modules" on the index: a new module is in the reference at once.
API_PAGES = {
    "api/envs.md": ("Environments", "The Gymnasium environments, the options schema they "
                    "share, and the adapters that connect them to Stable-Baselines3 and to "
                    "the controllers (`prox_env/envs/`).",
                    ["prox_env", "prox_env.envs", "prox_env.envs.env", "prox_env.envs.vector_env",
                     "prox_env.envs.env_setup", "prox_env.envs.sb3",
                     "prox_env.envs.policy_adapter", "prox_env.envs.render", "prox_env.extras"]),
    "api/task.md": ("Task and scoring", "The compiled transition and laws, the one reward and "
                    "the metrics every policy is scored with, the observation, the episode "
                    "draws, the controller interface and the closed-loop simulation "
                    "(`prox_env/task/`).",
                    ["prox_env.task", "prox_env.task.kernel", "prox_env.task.laws",
                     "prox_env.task.scoring", "prox_env.task.observation",
                     "prox_env.task.episode", "prox_env.task.control", "prox_env.task.sim"]),
    "api/config.md": ("Scenario and configuration", "The scenario schema, the validation "
                      "toolkit behind every user-facing value, and the quantities derived "
                      "from a scenario (`prox_env/scenario/`).",
                      ["prox_env.scenario", "prox_env.scenario.config",
                       "prox_env.scenario.validation", "prox_env.scenario.derived",
                       "prox_env.scenario.streams"]),
    "api/physics.md": ("Physics", "The SE(3) toolkit, the orbit, the truth model and its "
                       "integrator, the actuators, the relative state and the flat array "
                       "layouts (`prox_env/physics/`; [the model](../model.md) is the "
                       "document behind them).",
                       ["prox_env.physics", "prox_env.physics.lie", "prox_env.physics.dynamics",
                        "prox_env.physics.reference", "prox_env.physics.orbit",
                        "prox_env.physics.relative", "prox_env.physics.actuators",
                        "prox_env.physics.layout"]),
    "api/baselines.md": ("Baselines", "The controller registry and its plugins, TSMC, AVFTC, "
                         "the Γ schedule, the residual env and the paper reproduction ([the "
                         "baselines guide](../baselines.md) shows how they are used).",
                         ["prox_env.baselines", "prox_env.baselines.registry",
                          "prox_env.baselines.plugins", "prox_env.baselines.tsmc",
                          "prox_env.baselines.avftc",
                          "prox_env.baselines.schedule", "prox_env.baselines.settings",
                          "prox_env.baselines.kernel_laws", "prox_env.baselines.residual",
                          "prox_env.baselines.reproduce", "prox_env.baselines.report"]),
    "api/agents.md": ("Agents", "Training, evaluation, the leaderboard, policy loading, "
                      "campaigns and sweeps ([agents](../agents.md) and [campaigns and "
                      "Ray](../campaigns.md) show how they are used).",
                      ["prox_env.agents", "prox_env.agents.evaluate", "prox_env.agents.train",
                       "prox_env.agents.config", "prox_env.agents.envs",
                       "prox_env.agents.policies", "prox_env.agents.campaign",
                       "prox_env.agents.tune"]),
    "api/cli.md": ("Command line", "The `prox-env` command line's modules ([the "
                   "command-line page](../cli.md) lists every subcommand and flag, "
                   "generated from the parser).",
                   ["prox_env.cli", "prox_env.cli.agents", "prox_env.cli.bench"]),
}
#: The env library's folders (one per layer), each the package prox_env.<folder>.
ENV_LIBRARY_FOLDERS = ("physics", "scenario", "task", "envs")
#: Packages whose unlisted submodules go to a page of their own.
API_PACKAGE_PAGES = {"prox_env.baselines": "api/baselines.md", "prox_env.agents": "api/agents.md",
                     "prox_env.cli": "api/cli.md", "prox_env.physics": "api/physics.md",
                     "prox_env.scenario": "api/config.md", "prox_env.task": "api/task.md",
                     "prox_env.envs": "api/envs.md"}
PUBLIC_PACKAGES = ("prox_env", *(f"prox_env.{d}" for d in ENV_LIBRARY_FOLDERS),
                   "prox_env.baselines", "prox_env.agents", "prox_env.cli")


def package_folder(package: str) -> Path:
    """The repository folder of one of :data:`PUBLIC_PACKAGES`."""
    if package == "prox_env":
        return REPO / "prox_env"
    sub = package.split(".")[1]
    return REPO / "prox_env" / sub if sub in ENV_LIBRARY_FOLDERS else REPO / sub


def public_modules() -> list[str]:
    """Every public module of the installed packages (no leading underscore), read from
    the source folders (nothing is imported)."""
    names = list(PUBLIC_PACKAGES)
    folders = {package: package_folder(package) for package in PUBLIC_PACKAGES}
    for package in PUBLIC_PACKAGES:
        for path in sorted(folders[package].glob("*.py")):
            if not path.stem.startswith("_"):
                names.append(f"{package}.{path.stem}")
    return names


def api_layout() -> tuple[dict[str, list[str]], list[str]]:
    """({page: modules}, modules of "More modules"): every public module exactly once."""
    pages = {page: [m for m in modules] for page, (_, _, modules) in API_PAGES.items()}
    listed = {m for modules in pages.values() for m in modules}
    more = []
    for module in public_modules():
        if module in listed:
            continue
        package = module.rsplit(".", 1)[0]
        if package in API_PACKAGE_PAGES:
            pages[API_PACKAGE_PAGES[package]].append(module)
        else:
            more.append(module)
    return pages, more


def _directive(module: str) -> str:
    """``::: module``; a package that only re-exports (it has ``__all__``) shows its
    docstring alone, since its members are documented in their own modules."""
    init = package_folder(module) / "__init__.py" if module in PUBLIC_PACKAGES else None
    if module in PUBLIC_PACKAGES and "__all__" in init.read_text(encoding="utf-8"):
        return f"::: {module}\n    options:\n      members: false"
    return f"::: {module}"


def api_page(page: str) -> str:
    """One page of the reference: a ``::: module`` directive per module."""
    title, intro, _ = API_PAGES[page]
    modules = api_layout()[0][page]
    return "\n\n".join([f"# {title}", intro, *map(_directive, modules)]) + "\n"


def api_index() -> str:
    """The reference's first page: which page holds which module."""
    pages, more = api_layout()
    lines = ["# API reference", "",
             "Generated from the docstrings of the public modules at every build "
             "(mkdocstrings). Everything installs under one import name, `prox_env`: the "
             "repository's folders `baselines/`, `agents/` and `cli/` are the packages "
             "`prox_env.baselines`, `prox_env.agents` and `prox_env.cli`. A role in a "
             "docstring, such as ``:class:`~prox_env.envs.env.ProxOpsEnv` ``, links to its "
             "target.", "", "| page | modules |", "|---|---|"]
    for page, modules in pages.items():
        lines.append(f"| [{API_PAGES[page][0]}]({page.removeprefix('api/')}) | "
                     + ", ".join(f"`{m}`" for m in modules) + " |")
    if more:
        lines += ["", "## More modules", "", *map(_directive, more)]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------
# Sections generated inside hand-written pages: <!-- gen:NAME --> markers
# --------------------------------------------------------------------------------------

def shipped_agents_table() -> str:
    """The shipped agents (agents/models/*/), from the files shipped with each: the task,
    its interface, the steps and wall time of its training."""
    from prox_env.agents.policies import SHIPPED_MODELS, shipped_agents
    rows = ["| agent | algorithm | trained on | observation | steps | wall time (s) |",
            "|---|---|---|---|---|---|"]
    for name in shipped_agents():
        folder = SHIPPED_MODELS / name
        spec = json.loads((folder / "env_spec.json").read_text(encoding="utf-8"))
        training = json.loads((folder / "training.json").read_text(encoding="utf-8"))
        steps = training.get("total_timesteps", training.get("timesteps"))
        wall = training.get("total_wall_time_s", training.get("wall_time_s"))
        rows.append(f"| `{name}` | {training.get('algo', '?').upper()} | `{spec['env_id']}` | "
                    f"{spec['observation_shape'][0]} entries | "
                    f"{steps:,} | {wall:,.0f} |" if steps and wall else
                    f"| `{name}` | {training.get('algo', '?').upper()} | `{spec['env_id']}` | "
                    f"{spec['observation_shape'][0]} entries | – | – |")
    return "\n".join(rows)


def packaged_configs_list() -> str:
    """The packaged agent, campaign and sweep files (configs/)."""
    lines = []
    for folder, what in (("agents", "agent configurations (`prox-env train --config NAME`)"),
                         ("campaigns", "campaigns (`prox-env campaign NAME`)"),
                         ("sweeps", "sweeps (`prox-env tune NAME`)")):
        names = sorted(p.stem for p in (REPO / "configs" / folder).glob("*.yaml"))
        lines.append(f"* {what}: " + ", ".join(f"`{n}`" for n in names))
    return "\n".join(lines)


def paper_leaderboard() -> str:
    """Every policy of the leaderboard on the paper case (one deterministic episode each),
    flown at build time: the table ``prox-env compare`` prints first."""
    from prox_env.agents.evaluate import PAPER_ENV, evaluate, leaderboard, markdown_table
    summaries, _ = evaluate(leaderboard(), env_id=PAPER_ENV, episodes=1, seed=0)
    return markdown_table(summaries)


def array_layouts() -> str:
    """Every flat array layout of the env library (``prox_env.task.kernel.LAYOUTS``), a
    table each, generated from its declaration."""
    from prox_env.task.kernel import LAYOUTS
    parts = []
    for lay in LAYOUTS:
        parts += [f"#### {lay.title[0].upper()}{lay.title[1:]}", "",
                  f"{lay.doc[0].upper()}{lay.doc[1:]}; {lay.size} entries.", "", lay.table(), ""]
    return "\n".join(parts)


SECTIONS = {"shipped_agents": shipped_agents_table, "packaged_configs": packaged_configs_list,
            "paper_leaderboard": paper_leaderboard, "layouts": array_layouts}
MARKER = re.compile(r"<!-- gen:(\w+) -->")


def fill_sections(markdown: str) -> str:
    """``markdown`` with each ``<!-- gen:NAME -->`` marker replaced by its section."""
    return MARKER.sub(lambda m: SECTIONS[m.group(1)](), markdown)


PAGES = {"environment.md": environment_page, "cli.md": cli_page, "api/index.md": api_index,
         **{page: (lambda page=page: api_page(page)) for page in API_PAGES}}


# --------------------------------------------------------------------------------------
# The API reference's source tree
# --------------------------------------------------------------------------------------

def api_source_tree(root: Path = API_SOURCE_TREE) -> Path:
    """The installed layout for griffe (which reads the sources, not the import system):
    ``root/prox_env/`` with a link to every entry of prox_env/ and to baselines/, agents/,
    cli/ and configs/ under their installed names. Rebuilt every time (cheap)."""
    pkg = root / "prox_env"
    if pkg.exists():
        for entry in pkg.iterdir():
            entry.unlink() if entry.is_symlink() or entry.is_file() else None
    pkg.mkdir(parents=True, exist_ok=True)
    for entry in sorted((REPO / "prox_env").iterdir()):
        if entry.name != "__pycache__":
            (pkg / entry.name).symlink_to(entry)
    for name in SUBPACKAGES:
        (pkg / name).symlink_to(REPO / name)
    return root


# --------------------------------------------------------------------------------------
# mkdocs hooks (mkdocs.yml: hooks: [tools/gen_docs.py])
# --------------------------------------------------------------------------------------

def on_startup(command, dirty, **kwargs):
    """Make the API source tree before any plugin is configured."""
    api_source_tree()


def on_config(config, **kwargs):
    """Make the API source tree (again: ``mkdocs serve`` reloads) before mkdocstrings
    reads it."""
    api_source_tree()
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))
    return config


def on_files(files, config, **kwargs):
    """Add the generated pages to the site (they are not files in docs/)."""
    from mkdocs.structure.files import File
    for name, make in PAGES.items():
        if files.get_file_from_path(name) is not None:
            raise RuntimeError(f"docs/{name} exists, but the page is generated by "
                               f"tools/gen_docs.py: remove the file")
        files.append(File.generated(config, name, content=make()))
    return files


def on_page_markdown(markdown, page, config, files, **kwargs):
    """Fill the generated sections of hand-written pages."""
    return fill_sections(markdown)


# --------------------------------------------------------------------------------------
# griffe extension (mkdocs.yml: mkdocstrings ... extensions: [tools/gen_docs.py:RuntimeDocstrings])
# --------------------------------------------------------------------------------------

try:
    import griffe as _griffe
except ImportError:  # the docs extra is not installed: the page generators still work
    _griffe = None

if _griffe is not None:
    class RuntimeDocstrings(_griffe.Extension):
        """Docstrings for the API reference: reST roles as cross-references,
        "docs/model.md §N" as links, ``#:`` comments as the docstrings of the attributes
        they precede, and the imported docstring where the code completes one at import
        (``X.__doc__ = ...``)."""

        def __init__(self) -> None:
            super().__init__()
            self._anchors = model_anchors()

        def on_package(self, *, pkg, loader, **kwargs) -> None:
            """Once the whole package is loaded, every name can be resolved."""
            collection = loader.modules_collection

            def known(path: str) -> bool:
                try:
                    collection.get_member(path)
                    return True
                except (KeyError, ValueError, AttributeError):
                    return False
                except Exception:  # an alias that cannot be resolved
                    return False

            for obj in self._walk(pkg):
                if obj.docstring is None and obj.is_attribute:
                    self._comment_docstring(obj)
                if obj.docstring is None:
                    continue
                self._runtime_docstring(obj)
                scopes = [obj.path, obj.module.path]
                if obj.module.parent is not None:
                    scopes.append(obj.module.parent.path)
                scopes.append(pkg.path)

                def resolve(target: str, scopes=scopes):
                    target = target.strip("()")
                    candidates = [target] + [f"{s}.{target}" for s in scopes]
                    # a name under an env-library path of 0.2 (prox_env.kernel...): its
                    # module now (prox_env._aliases, what the import system also does)
                    candidates = [_moved_name(c) for c in candidates]
                    return next((c for c in candidates if known(c)), None)

                obj.docstring.value = convert_text(obj.docstring.value, resolve, self._anchors)

        def _walk(self, obj, seen=None):
            seen = set() if seen is None else seen
            if obj.path in seen:
                return
            seen.add(obj.path)
            yield obj
            for member in obj.members.values():
                if member.is_alias:
                    continue
                yield from self._walk(member, seen)

        @staticmethod
        def _comment_docstring(attr) -> None:
            """The ``#:`` comment lines right above an attribute (Sphinx's form, which the
            code uses for constants and dataclass fields) as its docstring."""
            try:
                lines = attr.module.lines
            except Exception:  # noqa: BLE001 (no source)
                return
            if not attr.lineno or attr.lineno > len(lines):
                return
            comment = []
            i = attr.lineno - 2
            while i >= 0 and lines[i].strip().startswith("#:"):
                comment.insert(0, lines[i].strip()[2:].strip())
                i -= 1
            if comment:
                attr.docstring = _griffe.Docstring("\n".join(comment), parent=attr)

        @staticmethod
        def _runtime_docstring(obj) -> None:
            if not (obj.is_class or obj.is_function):
                return
            source = obj.module.filepath
            try:
                text = Path(source).read_text(encoding="utf-8")
            except (OSError, TypeError):
                return
            if f"{obj.name}.__doc__ =" not in text:
                return
            try:
                module = importlib.import_module(obj.module.path)
                live = inspect.getdoc(getattr(module, obj.name))
            except Exception:  # noqa: BLE001 (the static docstring stays)
                return
            if live:
                obj.docstring.value = live


# --------------------------------------------------------------------------------------

def main(argv=None) -> int:
    """Write the generated pages to a folder (default build/docs-generated)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "build" / "docs-generated"),
                        help="folder for environment.md and cli.md")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, make in PAGES.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(make(), encoding="utf-8")
        print(out / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
