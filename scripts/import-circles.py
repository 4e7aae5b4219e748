"""Checks that no crate of the workspace has an import circle between its modules.

Reads every crate's `src/` as text: each file is a module, and a path
`crate::a::b`, `crate::{a, b}` or `super::a` outside comments and the unit tests
is an edge to the longest module it names. A module's own submodules and
ancestors do not count (a parent re-exports its children). Prints each crate's
circles and exits 1 if there is one. Run from the repository: `python3
scripts/import-circles.py`.
"""
import os, re, sys
root = sys.argv[1] if len(sys.argv) > 1 else "."
found = False
def modname(crate_src, path):
    rel = os.path.relpath(path, crate_src)[:-3]
    parts = rel.split(os.sep)
    if parts[-1] in ('mod', 'lib', 'main'): parts = parts[:-1]
    return parts
for crate in sorted(os.listdir(os.path.join(root, 'crates'))):
    src = os.path.join(root, 'crates', crate, 'src')
    if not os.path.isdir(src): continue
    mods = {}
    for d, _, fs in os.walk(src):
        for f in fs:
            if f.endswith('.rs'):
                p = os.path.join(d, f); mods[tuple(modname(src, p))] = p
    known = set(mods)
    def resolve(path_parts):
        # longest known module prefix
        for k in range(len(path_parts), 0, -1):
            if tuple(path_parts[:k]) in known: return tuple(path_parts[:k])
        return None
    edges = {}
    for m, p in mods.items():
        text = '\n'.join(l for l in open(p).read().split('\n') if not l.strip().startswith('//'))
        # drop test modules
        cut = text.find('#[cfg(test)]\nmod tests')
        if cut >= 0: text = text[:cut]
        if p.endswith('tests.rs'): continue
        targets = set()
        # expand `use crate::{a, b::c}` roughly: take identifiers after crate:: and after crate::{
        for mm in re.finditer(r'crate::((?:\w+::)*\w+)', text):
            t = resolve(mm.group(1).split('::'))
            if t: targets.add(t)
        for mm in re.finditer(r'crate::\{([^}]*)\}', text):
            for item in mm.group(1).split(','):
                item = item.strip().split('::')
                t = resolve([x.strip() for x in item if x.strip()])
                if t: targets.add(t)
        for mm in re.finditer(r'\bsuper::((?:\w+::)*\w+)', text):
            base = list(m) if not (p.endswith('mod.rs') or p.endswith('lib.rs')) else list(m)+['_']
            parent = base[:-1]
            t = resolve(parent + mm.group(1).split('::'))
            if t: targets.add(t)
        # a module's own children and ancestors are not circles of interest
        edges[m] = {t for t in targets if t != m and t[:len(m)] != m and m[:len(t)] != t}
    # cycles via Tarjan SCC
    index = {}; low = {}; st = []; on = set(); sccs = []; c = [0]
    sys.setrecursionlimit(10000)
    def strong(v):
        index[v] = low[v] = c[0]; c[0] += 1; st.append(v); on.add(v)
        for w in edges.get(v, ()):
            if w not in index: strong(w); low[v] = min(low[v], low[w])
            elif w in on: low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = st.pop(); on.discard(w); comp.append(w)
                if w == v: break
            if len(comp) > 1: sccs.append(comp)
    for v in list(edges): 
        if v not in index: strong(v)
    circles = [' -> '.join('::'.join(x) or 'lib' for x in comp) for comp in sccs]
    found = found or bool(circles)
    print(f"{crate}: {len(mods)} modules, " + ("circles: " + "; ".join(circles) if circles else "no import circle"))
sys.exit(1 if found else 0)
