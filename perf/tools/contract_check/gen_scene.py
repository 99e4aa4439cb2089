import json, math, sys
# table workcell with a thin pole, camera circling via keyframes
def look(eye, target):
    return eye, target
offset = [float(v) for v in (sys.argv[2].split(',') if len(sys.argv) > 2 else ['0','0','0'])]
def off(p): return [p[0]+offset[0], p[1]+offset[1], p[2]+offset[2]]
frames = 40
kf = []
# camera motion: keyframes with positions; orientation via quaternions looking at target
import numpy as np
def quat_look(eye, target, up=(0,0,1)):
    z = np.array(target)-np.array(eye); z/=np.linalg.norm(z)
    x = np.cross(z, up); x/=np.linalg.norm(x)   # x right: z cross up? optical: x right, y down
    y = np.cross(z, x)
    R = np.stack([x,y,z],axis=1)
    # rotation matrix to quaternion
    t = np.trace(R)
    if t > 0:
        s = math.sqrt(t+1.0)*2; w=0.25*s; qx=(R[2,1]-R[1,2])/s; qy=(R[0,2]-R[2,0])/s; qz=(R[1,0]-R[0,1])/s
    else:
        i = np.argmax(np.diag(R))
        if i==0:
            s=math.sqrt(1+R[0,0]-R[1,1]-R[2,2])*2; w=(R[2,1]-R[1,2])/s; qx=0.25*s; qy=(R[0,1]+R[1,0])/s; qz=(R[0,2]+R[2,0])/s
        elif i==1:
            s=math.sqrt(1+R[1,1]-R[0,0]-R[2,2])*2; w=(R[0,2]-R[2,0])/s; qx=(R[0,1]+R[1,0])/s; qy=0.25*s; qz=(R[1,2]+R[2,1])/s
        else:
            s=math.sqrt(1+R[2,2]-R[0,0]-R[1,1])*2; w=(R[1,0]-R[0,1])/s; qx=(R[0,2]+R[2,0])/s; qy=(R[1,2]+R[2,1])/s; qz=0.25*s
    return [qx,qy,qz,w]
target=[0,0,0.85]
for k in range(5):
    a = -math.pi/2 + (k-2)*0.5
    eye=[1.6*math.cos(a), 1.6*math.sin(a), 1.6]
    kf.append({"t_s": k*frames/4/30.0, "pose": {"position": off(eye), "quaternion_xyzw": quat_look(eye,target)}})
sc = {"name":"table_arm","frames":frames,
 "cameras":[{"motion":{"type":"keyframes","interpolation":"linear","keyframes":kf},
   "noise_sigma_m":0.001,"noise_sigma_per_m2":0.0015,"dropout_prob":0.01,"seed":7}],
 "objects":[
  {"name":"floor","type":"plane","half_x_m":2,"half_y_m":2,"pose":{"position":off([0,0,0])}},
  {"name":"table","type":"box","half_extents_m":[0.6,0.4,0.02],"pose":{"position":off([0,0,0.73])}},
  {"name":"pole","type":"capsule","radius_m":0.008,"half_length_m":0.4,"pose":{"position":off([0.35,0.2,1.15])}},
  {"name":"bar","type":"capsule","radius_m":0.006,"half_length_m":0.3,"pose":{"position":off([-0.1,0.3,1.2]),"rpy_deg":[0,90,0]}},
  {"name":"box","type":"box","half_extents_m":[0.08,0.08,0.1],"pose":{"position":off([-0.35,-0.15,0.85])}}
 ]}
json.dump(sc, open(sys.argv[1],'w'), indent=1)
