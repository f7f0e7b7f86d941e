MeshVersionFormatted 2
Dimension 2
SolAtVertices
3
1 3
1 0 1
2 0.5 3
4 0 4
End
