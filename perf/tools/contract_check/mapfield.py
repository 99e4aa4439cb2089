import numpy as np, struct, sys, json
import os; sys.path.insert(0,os.environ.get('IDMP_PY','build/python')); import idmp
def load(f):
    b=open(f,'rb').read(); L=struct.unpack_from('<Q',b,16)[0]; cfg=json.loads(b[24:24+L]); N=struct.unpack_from('<Q',b,24+L)[0]
    P=np.frombuffer(b,dtype='<f8',count=3*N,offset=32+L).reshape(N,3).copy(); return cfg,P
cfg,P=load(sys.argv[1]); off=np.array([float(v) for v in sys.argv[3].split(',')])
A=np.genfromtxt(sys.argv[2],delimiter=',',names=True); Q=np.stack([A['x'],A['y'],A['z']],1)
for name,shift in [('as saved',np.zeros(3)),('shifted to origin',-off)]:
    f=idmp.DistanceField(); f.insert(P+shift); f.refit(); r=f.snapshot().query(Q+shift)
    print(name, type(r), (r.keys() if isinstance(r,dict) else len(r)))
    d=r[0] if not isinstance(r,dict) else r['distance']; g=r[1] if not isinstance(r,dict) else r['gradient']
    g=np.asarray(g).reshape(-1,3); n=np.linalg.norm(g,axis=1)
    print('  max |g| %.3f  n(|g|>1.2) %d  |d - file| max %.4f'%(n.max(), (n>1.2).sum(), np.max(np.abs(np.asarray(d)-A['distance']))))
