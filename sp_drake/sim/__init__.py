"""The simulated world, by job:

- `robot/`: the Stretch (description, meshes, actuators, head camera) and an object it carries;
- `models/`: parametric furniture and objects built from primitive parts;
- `scene/`: the typed scene description, the room sampler with its layout and placement
  tables, physical checks, and adding a scene to a plant;
- `render/`: cameras, the VTK renderer set-up, rendering any view and writing it to files;
- `truth/`: render labels and the ground-truth masks recovered from them;
- `station.py`: the diagram that puts a scene, the robot and cameras together.
"""
