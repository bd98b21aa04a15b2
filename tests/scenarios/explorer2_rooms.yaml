# The second wall follower in the four rooms (report 4.2.2): it goes round its room
# along the walls, past the doorways, with no gap and no contact.
name: explorer2-rooms
spec: ../../specs/explorer2.yaml
world: ../../worlds/rooms.yaml
duration: 300
expect:
  - contacts: {max: 0}
  - wall_gaps: {max: 1}          # the rest of the outer wall, never reached
  - walls_mapped: {min: 0.3}
