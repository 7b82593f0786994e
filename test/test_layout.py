"""The import direction the layout promises (docs/design.md, "Layout")."""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def imports_of(path):
    """Return every module a file imports, at any depth (function-level imports too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out.update(f'{node.module}.{a.name}' for a in node.names)
    return out


def modules(package):
    """Return (dotted name, path) of every module of a top-level package."""
    for path in sorted((REPO / package).rglob('*.py')):
        yield '.'.join(path.relative_to(REPO).with_suffix('').parts), path


def test_the_simulator_never_imports_the_controllers():
    offenders = {name: sorted(m for m in imports_of(path) if m.startswith('biped_control'))
                 for name, path in modules('biped_sim')}
    assert not {k: v for k, v in offenders.items() if v}


def test_only_nodes_and_console_scripts_import_nodes_and_nothing_imports_a_console_script():
    for package in ('biped_sim', 'biped_control'):
        for name, path in modules(package):
            role = name.split('.')[1] if name.count('.') > 1 else ''
            imported = imports_of(path)
            cli = sorted(m for m in imported if 'cli' in m.split('.') and m.startswith('biped_'))
            assert not cli, f'{name} imports {cli}'
            if role not in ('nodes', 'cli'):
                nodes = sorted(m for m in imported if m.startswith(('biped_sim.nodes',
                                                                    'biped_control.nodes')))
                assert not nodes, f'{name} imports {nodes}'


def test_every_module_lives_in_a_role_folder():
    for package in ('biped_sim', 'biped_control'):
        flat = sorted(p.name for p in (REPO / package).glob('*.py') if p.name != '__init__.py')
        assert not flat, f'{package}/ has modules outside its role folders: {flat}'
