# plant_sim: see README.md
