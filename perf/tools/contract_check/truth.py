import json, sys, numpy as np
def rpy(r,p,y):
    r,p,y=np.radians([r,p,y])
    Rx=np.array([[1,0,0],[0,np.cos(r),-np.sin(r)],[0,np.sin(r),np.cos(r)]])
    Ry=np.array([[np.cos(p),0,np.sin(p)],[0,1,0],[-np.sin(p),0,np.cos(p)]])
    Rz=np.array([[np.cos(y),-np.sin(y),0],[np.sin(y),np.cos(y),0],[0,0,1]])
    return Rz@Ry@Rx
def dist(sc, P):
    D=np.full(len(P),np.inf)
    for o in sc["objects"]:
        pose=o.get("pose",{}); t=np.array(pose.get("position",[0,0,0]),float)
        R=rpy(*pose["rpy_deg"]) if "rpy_deg" in pose else np.eye(3)
        L=(P-t)@R   # object coords
        ty=o["type"]
        if ty=="box":
            h=np.array(o["half_extents_m"]); q=np.abs(L)-h
            out=np.linalg.norm(np.maximum(q,0),axis=1); inn=np.minimum(np.max(q,axis=1),0)
            d=np.abs(out+inn)  # unsigned distance to surface
        elif ty=="plane":
            hx,hy=o.get("half_x_m",1),o.get("half_y_m",1)
            c=np.stack([np.clip(L[:,0],-hx,hx),np.clip(L[:,1],-hy,hy),np.zeros(len(L))],1)
            d=np.linalg.norm(L-c,axis=1)
        elif ty=="capsule":
            r,h=o.get("radius_m",0.05),o.get("half_length_m",0.1)
            z=np.clip(L[:,2],-h,h); c=np.stack([0*z,0*z,z],1)
            d=np.abs(np.linalg.norm(L-c,axis=1)-r)
        elif ty=="sphere":
            d=np.abs(np.linalg.norm(L,axis=1)-o.get("radius_m",0.1))
        D=np.minimum(D,d)
    return D
if __name__=="__main__":
    sc=json.load(open(sys.argv[1])); import csv
    A=np.genfromtxt(sys.argv[2],delimiter=',',names=True)
    P=np.stack([A['x'],A['y'],A['z']],1)
    off=np.array([float(v) for v in sys.argv[3].split(',')]) if len(sys.argv)>3 else 0
    T=dist(sc,P)
    E=A['distance']-T
    bands=[(0,0.05),(0.05,0.1),(0.1,0.2),(0.2,0.5)]
    for lo,hi in bands:
        m=(T>=lo)&(T<hi)&np.isfinite(A['distance'])
        if m.sum(): print(f"band {lo}-{hi}: n={m.sum()} mean|e|={np.mean(np.abs(E[m])):.4f} p95={np.percentile(np.abs(E[m]),95):.4f} max={np.max(np.abs(E[m])):.4f} bias={np.mean(E[m]):+.4f}")
    print("nonfinite", np.sum(~np.isfinite(A['distance'])))
