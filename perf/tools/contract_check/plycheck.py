import numpy as np, sys, json
sys.path.insert(0,__file__.rsplit('/',1)[0]); from truth import dist
def readply(f):
    data=open(f,'rb').read(); i=data.index(b'end_header\n')+11; hdr=data[:i].decode()
    n=int([l for l in hdr.split('\n') if l.startswith('element vertex')][0].split()[2])
    props=[l.split() for l in hdr.split('\n') if l.startswith('property')]
    dt=np.dtype([(p[2],{'float':'<f4','double':'<f8'}[p[1]]) for p in props])
    if 'ascii' in hdr: return np.loadtxt(data[i:].decode().splitlines())
    a=np.frombuffer(data[i:i+n*dt.itemsize],dtype=dt); return np.stack([a['x'],a['y'],a['z']],1).astype(float)
P=readply(sys.argv[2]); sc=json.load(open(sys.argv[1]))
off=np.array([float(v) for v in sys.argv[3].split(',')]) if len(sys.argv)>3 else np.zeros(3)
P=P-off
D=dist(sc,P)
print("points",len(P),"dist to truth: p50 %.4f p95 %.4f p99 %.4f max %.4f"%tuple(np.percentile(D,[50,95,99,100])))
print("far (>3cm) points:",np.sum(D>0.03))
for o in sc["objects"]:
    s={"objects":[o]}; d=dist(s,P); print(o["name"], "points within 1.5cm:", np.sum(d<0.015))
