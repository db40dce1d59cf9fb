#!/usr/bin/env python3
"""No call cycle between core's files (issue 26): the file-level call graph
of the object files in the folders given, file A -> file B when A's object
has an undefined symbol that B's object defines (strong, non-inline
definitions: nm type T/D/B/R). Prints the counts and every strongly
connected component of more than one file (a call cycle), with the symbols
behind its edges; exits 1 when there is one. -v prints every edge.
  tests/structure/call_cycles.py OBJDIR... [-v]"""
import subprocess, sys, os, collections
objdirs = [a for a in sys.argv[1:] if a != '-v']
objs = sorted(os.path.join(d, f) for d in objdirs for f in os.listdir(d) if f.endswith('.o'))
if not objs:
    sys.exit('call_cycles: no object files in ' + ' '.join(objdirs) + ' (a unity build has none)')
undef = collections.defaultdict(set)
owner = collections.defaultdict(set)
for o in objs:
    name = os.path.basename(o)[:-2]
    out = subprocess.run(['nm', '-P', o], capture_output=True, text=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 2: continue
        sym, t = parts[0], parts[1]
        if t in 'TDBR': owner[sym].add(name)
        elif t == 'U': undef[name].add(sym)
edges = collections.defaultdict(set)
for a in undef:
    for s in undef[a]:
        for b in owner.get(s, ()):
            if b != a: edges[a].add(b)
# Tarjan
index, low, st, on, sccs, cnt = {}, {}, [], set(), [], [0]
def strong(v):
    index[v] = low[v] = cnt[0]; cnt[0] += 1; st.append(v); on.add(v)
    for w in edges.get(v, ()):
        if w not in index: strong(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        c = []
        while True:
            w = st.pop(); on.discard(w); c.append(w)
            if w == v: break
        sccs.append(c)
sys.setrecursionlimit(10000)
for v in [os.path.basename(o)[:-2] for o in objs]:
    if v not in index: strong(v)
if '-v' in sys.argv:
    for a in sorted(edges): print(a, '->', ' '.join(sorted(edges[a])))
cyc = [sorted(c) for c in sccs if len(c) > 1]
print('files:', len(objs), 'edges:', sum(len(v) for v in edges.values()))
print('cycles:', cyc if cyc else 'none')
for c in cyc:
    for a in c:
        for b in sorted(edges[a] & set(c)):
            syms = sorted(s for s in undef[a] if b in owner.get(s, ()))
            dem = subprocess.run(['c++filt'], input='\n'.join(syms[:3]), capture_output=True, text=True).stdout.split('\n')
            print(f'  {a} -> {b}: {"; ".join(d for d in dem if d)[:300]}')
sys.exit(1 if cyc else 0)
