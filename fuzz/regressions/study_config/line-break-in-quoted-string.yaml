phantom:
 source: "a

