import numpy as np, json, sys
sys.path.insert(0,__file__.rsplit('/',1)[0]); from truth import dist
sc=json.load(open(sys.argv[1])); d=sys.argv[2]
off=np.array([float(v) for v in sys.argv[3].split(',')]) if len(sys.argv)>3 else np.zeros(3)
S=np.genfromtxt(d+'/spheres.csv',delimiter=',',names=True); js=json.load(open(d+'/summary.json'))
chk=set(js['checked_spheres'])
m=np.array([int(s) in chk for s in S['sphere']])
P=np.stack([S['x'],S['y'],S['z']],1)-off
# signed: only approximated with unsigned; for spheres, penetration if dist<radius
cl=dist(sc,P)-S['radius']
print(d, "success", js['success'], "reported min_clearance %.4f"%js['min_clearance_m'], "true min clearance (checked) %.4f"%cl[m].min(), "unchecked min %.4f"%(cl[~m].min() if (~m).any() else np.nan), "waypoints", len(set(S['t'])))
