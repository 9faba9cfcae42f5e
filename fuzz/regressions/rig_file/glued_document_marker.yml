%YAML:1.0
---AML:0
----th: 160
