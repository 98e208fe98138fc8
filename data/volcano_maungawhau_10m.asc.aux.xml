<PAMDataset>
  <PAMRasterBand band="1">
    <Metadata>
      <MDI key="STATISTICS_MAXIMUM">195</MDI>
      <MDI key="STATISTICS_MEAN">130.18786508385</MDI>
      <MDI key="STATISTICS_MINIMUM">94</MDI>
      <MDI key="STATISTICS_STDDEV">25.829898621675</MDI>
      <MDI key="STATISTICS_VALID_PERCENT">100</MDI>
    </Metadata>
  </PAMRasterBand>
</PAMDataset>
