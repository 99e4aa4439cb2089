import numpy as np, sys
# queries around pole (x=0.35,y=0.2, z 0.75..1.55), bar (y=0.3,z=1.2,x -0.4..0.2)
off=np.array([float(v) for v in sys.argv[2].split(',')]) if len(sys.argv)>2 else np.zeros(3)
rng=np.random.default_rng(1); Q=[]
for i in range(1500):
    z=rng.uniform(0.85,1.45); a=rng.uniform(0,2*np.pi); r=rng.uniform(0.015,0.25)
    Q.append([0.35+r*np.cos(a),0.2+r*np.sin(a),z])
for i in range(1500):
    x=rng.uniform(-0.3,0.1); a=rng.uniform(0,2*np.pi); r=rng.uniform(0.015,0.25)
    Q.append([x,0.3+r*np.cos(a),1.2+r*np.sin(a)])
Q=np.array(Q)+off
np.savetxt(sys.argv[1],Q,delimiter=',',header='x,y,z',comments='',fmt='%.6f')
