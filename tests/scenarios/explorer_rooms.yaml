# The first wall follower in the four rooms (report 4.2.1): it maps walls, with gaps.
# It touches wall ends: past one, sensor 1 sees nothing, the average of 0 and 1 reads
# far, and it veers into the end that sensor 0 sees (report figure 4.3).
name: explorer-rooms
spec: ../../specs/explorer.yaml
world: ../../worlds/rooms.yaml
duration: 300
expect:
  - walls_mapped: {min: 0.3}
  - wall_gaps: {max: 3}
  - distance: {min: 5000}
