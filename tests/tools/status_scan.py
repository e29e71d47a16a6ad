#!/usr/bin/env python3
"""Status changes between two builds of `stripes` on starts next to the fan centres and their
mirrors: each start through `stripes period` (checked), by both region methods at rtol 1e-6 ...
1e-12, and for every status that changed, whether the old `ok` period lay inside its bar of the
closed form (`--method exact`, where it answers).

    NEW=target/release/stripes OLD=/path/to/old/stripes python3 tests/tools/status_scan.py 1.5,0.1

Not run by CI (minutes of CPU): the closing note of 2026-12-16 used it for the region check
(3,600 results, 24 statuses changed, no period). Output also goes to status_scan.out.
"""
import json,subprocess,os,sys
os.environ["RAYON_NUM_THREADS"]="1"
N=os.environ.get("NEW","target/release/stripes"); O=os.environ["OLD"]
def run(B,sp,lam,mix,ys,meth,rtol=None,atol=None,to=300):
    cmd=[B,"period","--species",sp,"--lambda",str(lam),"--mix",mix,"--y0",",".join(ys),"--method",meth]
    if rtol: cmd+=["--rtol",rtol]
    if atol: cmd+=["--atol",atol]
    p=subprocess.run(["timeout",str(to)]+cmd,capture_output=True,text=True)
    if p.returncode!=0: return [None]*len(ys)
    return json.loads(p.stdout)
def wave(lam,mix): return json.loads(subprocess.run([N,"wave","--lambda",str(lam),"--mix",mix],capture_output=True,text=True).stdout)
from collections import Counter
cnt=Counter(); out=open("status_scan.out","w")
def P(*a):
    s=" ".join(map(str,a)); print(s,flush=True); out.write(s+"\n"); out.flush()
lams=[float(x) for x in sys.argv[1].split(",")]
for lam in lams:
  for mix in ["30:70","90:10","99:1","50:50"]:
    wv=wave(lam,mix); a=wv["xi_a"]; c=wv["xi_c"]; W=wv["width"]
    for sp in ["small","large"]:
      pts=[a,c,W-a,W-c]
      ys=[]
      for p in pts:
        for d in [1e-5,1e-7,1e-9,1e-11,1e-12]:
          for s in (1,-1):
            y=p+s*d
            lo,hi=(0,c) if sp=="small" else (a,W)
            if lo<y<hi: ys.append(repr(y))
      refs=None
      for meth in ["dop853-regions","dopri5-regions"]:
        for rt in ["1e-6","1e-8","1e-10","1e-12"]:
          r=run(N,sp,lam,mix,ys,meth,rt); o=run(O,sp,lam,mix,ys,meth,rt)
          for y,x,q in zip(ys,r,o):
            if x is None or q is None: cnt["fail"]+=1; continue
            if x["status"]==q["status"]: cnt["same "+x["status"]]+=1; continue
            if refs is None:
              f1=run(N,sp,lam,mix,ys,"exact")
              refs={yy:p1 for yy,p1 in zip(ys,f1)}
            p1=refs[y]
            ref=None
            if p1 and p1["status"]=="ok": ref=p1["period"]
            tag="changed %s->%s"%(q["status"],x["status"])
            if q["status"]=="ok" and ref is not None:
              e=abs(q["period"]-ref); inside=e<=q["period_error"]
              tag+=" old-inside-bar" if inside else " old-outside-bar"
              P(tag,sp,lam,mix,y,meth,rt,"old",q["period"],q["period_error"],"ref",ref,"err/bar %.3g"%(e/q["period_error"]),"ev",q["events"],x["reason"][:60] if x["reason"] else "")
            else:
              P(tag,sp,lam,mix,y,meth,rt,"ref",ref, x["reason"][:70] if x["reason"] else "")
            cnt[tag]+=1
P(dict(cnt))
