name: morphomesh
display_name: morphomesh
visibility: public
categories: ["Segmentation", "Utilities"]
contributions:
  commands:
    - id: morphomesh.sample_article
      python_name: morphomesh._napari._sample_data:article_sample
      title: Article-like shape (binary)
    - id: morphomesh.sample_micrograph
      python_name: morphomesh._napari._sample_data:micrograph_sample
      title: Micrograph-like segmentation (binary)
  sample_data:
    - command: morphomesh.sample_article
      key: article
      display_name: Article-like shape (morphomesh)
    - command: morphomesh.sample_micrograph
      key: micrograph
      display_name: Micrograph-like segmentation (morphomesh)
