import numpy as np, json, sys
sys.path.insert(0,__file__.rsplit('/',1)[0]); from truth import dist
exec(open(__file__.rsplit('/',1)[0]+'/plycheck.py').read().split('P=readply')[0])
sc=json.load(open(sys.argv[1])); A=np.genfromtxt(sys.argv[2],delimiter=',',names=True); X=readply(sys.argv[3])
off=np.array([float(v) for v in sys.argv[4].split(',')]) if len(sys.argv)>4 else np.zeros(3)
P=np.stack([A['x'],A['y'],A['z']],1)
from scipy.spatial import cKDTree
bf,_=cKDTree(X).query(P)
T=dist(sc,P-off); F=A['distance']
for lo,hi in [(0,0.05),(0.05,0.1),(0.1,0.2),(0.2,0.5)]:
    m=(T>=lo)&(T<hi)
    print(f"band {lo}-{hi}: field-bf mean {np.mean(F[m]-bf[m]):+.4f} max|.| {np.max(np.abs(F[m]-bf[m])):.4f} | bf-truth mean {np.mean(bf[m]-T[m]):+.4f} max {np.max(np.abs(bf[m]-T[m])):.4f}")
