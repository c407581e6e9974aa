"""Fails when a module of a library imports (with `use` or a `crate::` path) a module that
imports it back, directly or through others. Re-exports (`pub use`) are followed to the module
that defines the item; a parent importing its own child is not an edge; comments and test
modules are ignored.

    python3 .ci/module-cycles.py
"""
import os
import re
import sys
from collections import defaultdict

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates")
def modpath(src, f):
    rel=os.path.relpath(f,src)[:-3].split(os.sep)
    if rel[-1] in ('mod','lib','main'): rel=rel[:-1]
    return tuple(rel)
def uses(text, pub_only=None):
    out=[]
    for m in re.finditer(r'^\s*(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);',text,re.M):
        is_pub=bool(m.group(1)) and m.group(1).strip()=='pub' or (m.group(1) and 'crate' in m.group(1))
        u=re.sub(r'\s+','',m.group(2))
        mm=re.match(r'^((?:\w+::)*)\{(.*)\}$',u)
        if mm:
            base=[x for x in mm.group(1).split('::') if x]
            items=[]
            depth=0;cur=''
            for ch in mm.group(2):
                if ch=='{': depth+=1
                if ch=='}': depth-=1
                if ch==',' and depth==0: items.append(cur); cur=''
                else: cur+=ch
            if cur: items.append(cur)
            for it in items:
                if '{' in it:
                    b2,rest=it.split('::{',1)
                    for it2 in rest.rstrip('}').split(','):
                        out.append((bool(m.group(1)), base+b2.split('::')+it2.split('::')))
                else:
                    out.append((bool(m.group(1)), base+it.split('::')))
        else:
            out.append((bool(m.group(1)), u.split('::')))
    return out
total=0
for crate in sorted(os.listdir(root)):
    src=os.path.join(root,crate,'src')
    if not os.path.isdir(src): continue
    files=[os.path.join(d,f) for d,_,fs in os.walk(src) for f in fs if f.endswith('.rs')]
    mods={modpath(src,f):f for f in files}
    texts={m:re.sub(r'//[^\n]*','',open(f).read().split('#[cfg(test)]')[0]) for m,f in mods.items()}
    def children(m): return [x[-1] for x in mods if len(x)==len(m)+1 and x[:-1]==m]
    def absolute(m,p):
        if p[0]=='crate': return [],p[1:]
        if p[0]=='super': return list(m[:-1]),p[1:]
        if p[0]=='self': return list(m),p[1:]
        if p[0] in children(m): return list(m),p
        return None,None
    # re-export tables: module -> name -> path (absolute list)
    reexp=defaultdict(dict)
    for m,t in texts.items():
        for pub,p in uses(t):
            if not pub: continue
            base,rest=absolute(m,p)
            if base is None: continue
            name=rest[-1].split(' as ')[-1] if rest else None
            if name: reexp[m][name]=base+rest
    def resolve(base,rest,depth=0):
        tgt=list(base)
        for i,seg in enumerate(rest):
            if tuple(tgt+[seg]) in mods: tgt.append(seg)
            else:
                # seg is an item of module tgt: follow a re-export
                if depth<10 and seg in reexp.get(tuple(tgt),{}):
                    full=reexp[tuple(tgt)][seg]
                    return resolve([],full,depth+1)
                break
        return tuple(tgt)
    edges=defaultdict(set)
    for m,t in texts.items():
        for pub,p in uses(t):
            if pub: continue
            base,rest=absolute(m,p)
            if base is None: continue
            tgt=resolve(base,rest)
            if tgt!=m and tgt[:len(m)]!=m: edges[m].add(tgt)   # importing one's own child is not a cycle edge
        for q in re.findall(r'\bcrate((?:::\w+)+)',t):
            segs=[x for x in q.split('::') if x]
            tgt=resolve([],segs)
            if tgt!=m and tgt[:len(m)]!=m: edges[m].add(tgt)
    cyc=set()
    def dfs(n,stack):
        for x in edges[n]:
            if x in stack:
                c=stack[stack.index(x):]; cyc.add(frozenset(c)); 
                if frozenset(c) not in printed: printed.add(frozenset(c)); print(crate,' -> '.join('::'.join(y) or 'lib' for y in c+[x]))
            elif len(stack)<12: dfs(x,stack+[x])
    printed=set()
    for n in list(mods): dfs(n,[n])
    total+=len(printed)
print('module import cycles:', total)
sys.exit(1 if total else 0)
